"""The small SDK-style API of `Device`, after the Force Dimension SDK's dhd*/drd* calls.

Readouts come from the latest 1 kHz state; `move_to` and `hold` are the DRD-like
position control: a host-side PD loop run as a state listener (the reader thread, one
wrench per device tick), inside the firmware's force limits like any other command.

    dev = Device.open()                      # the first device found
    dev.identity()                           # node, protocol, state, calibration
    dev.get_joint_angles()                   # rad: 3 DELTA arms (IK of the device's geometry) + joystick
    dev.get_applied_force()                  # N, after the firmware's limiting
    dev.enable_forces(); dev.move_to((0, 0, -0.17)); dev.hold(); ...; dev.release()
    dev.set_effector_mass(0.12)              # kg, gravity compensation (parameter moving_mass)
    dev.set_floor(-0.19, stiffness=5000)     # a plane the device renders itself (protocol 3)
    dev.set_sphere((0, 0, -0.17), 0.02, 2000, slot=1); dev.clear_contact()
"""

from __future__ import annotations

import threading
from typing import Sequence

import numpy as np

PID_MOVING_MASS = 400  # firmware parameter `moving_mass`: calibrated mass for gravity compensation (kg)
GEOMETRY_IDS = (100, 101, 102, 103, 104, 105, 106)  # base/platform radius, upper arm, forearm, leg angles
# wrenches sent that the device's echo may lag behind before a contact-model refresh waits
# (one in flight plus one on the wire: a link that keeps up never lags more)
LINK_BEHIND_WRENCHES = 2
MOVE_GAINS = (200.0, 8.0)  # N/m, N*s/m: 1 cm error -> 2 N, well damped on the 0.2 kg platform


class SdkApi:
    """Mixed into cinegen.device.Device (which provides state, send_wrench, params)."""

    _saved_mass: float | None = None
    _geometry = None
    _holder = None
    _contact: dict | None = None  # slot -> primitive the reader keeps valid on the device
    _contact_seq = 0
    _contact_tick: int | None = None
    _contact_next = 0

    # --- readouts ---------------------------------------------------------------------------
    def get_position(self) -> np.ndarray:
        """Platform position (m), device base frame (z up)."""
        return self.state.position.copy()

    def get_orientation(self) -> np.ndarray:
        """Joystick orientation as a rotation matrix."""
        return self.state.orientation

    def get_orientation_angles(self) -> np.ndarray:
        return self.state.joystick.copy()

    def get_linear_velocity(self) -> np.ndarray:
        return self.state.velocity.copy()

    def get_angular_velocity(self) -> np.ndarray:
        return self.state.angular_velocity.copy()

    def get_buttons(self) -> int:
        return self.state.buttons

    def get_button(self, index: int) -> bool:
        return bool(self.state.buttons >> index & 1)

    def get_applied_force(self) -> np.ndarray | None:
        """Force (N) the device applies after its own limiting; None on a classic-CAN link
        (its state frames do not carry it)."""
        f = self.state.applied_force
        return None if f is None else np.array(f, dtype=float)

    def get_applied_torque(self) -> np.ndarray | None:
        t = self.state.applied_torque
        return None if t is None else np.array(t, dtype=float)

    def get_joint_angles(self) -> np.ndarray:
        """The six joint angles (rad): the three DELTA arms by inverse kinematics of the
        reported position with the device's own geometry parameters, then the joystick's
        roll, pitch, yaw."""
        from cinegen.calibration.delta import DeltaGeometry, KinematicsError, ik  # noqa: PLC0415
        from cinegen.device.client import DeviceError  # noqa: PLC0415

        if self._geometry is None:
            v = [float(self.read_param(pid)) for pid in GEOMETRY_IDS]
            self._geometry = DeltaGeometry(v[0], v[1], v[2], v[3], tuple(v[4:7]))
        st = self.state
        try:
            arms = ik(self._geometry, st.position)
        except KinematicsError:
            raise DeviceError(f"{self.url}: no joint angles for the reported position "
                              f"{np.round(st.position * 1e3, 2).tolist()} mm (state {st.state}: "
                              f"not homed yet? `calibrate()` homes it)") from None
        return np.concatenate([arms, st.joystick])

    def identity(self) -> dict:
        from cinegen.device.identity import identify  # noqa: PLC0415

        return identify(self)

    # --- commands ---------------------------------------------------------------------------
    def set_force(self, force: Sequence[float]) -> int:
        return self.send_wrench(force, self._torque)

    def set_torque(self, torque: Sequence[float]) -> int:
        return self.send_wrench(self._force, torque)

    def set_force_and_torque(self, force: Sequence[float], torque: Sequence[float]) -> int:
        return self.send_wrench(force, torque)

    def enable_force(self, on: bool = True) -> None:
        self.enable_forces() if on else self.disable_forces()

    def set_gravity_compensation(self, on: bool) -> None:
        """Firmware gravity compensation of the moving parts on/off (parameter 400, kg)."""
        if on:
            if self._saved_mass is not None:
                self.write_param(PID_MOVING_MASS, self._saved_mass)
                self._saved_mass = None
        elif self._saved_mass is None:
            self._saved_mass = float(self.read_param(PID_MOVING_MASS))
            self.write_param(PID_MOVING_MASS, 0.0)

    def set_effector_mass(self, kg: float) -> None:
        """Mass (kg) of the moving parts and tool the firmware's gravity compensation carries
        (parameter `moving_mass`; not persisted: `persist_params()` for that)."""
        from cinegen.device.params import ParamTable  # noqa: PLC0415

        ParamTable.load()["moving_mass"].check(float(kg))
        self.write_param(PID_MOVING_MASS, float(kg))

    # --- local contact model (protocol 3): the device renders it at 1 kHz -----------------------
    def set_floor(self, z: float, stiffness: float = 5000.0, damping: float = 0.0, *, slot: int = 0) -> None:
        """A horizontal floor at height z (m): solid below, pushing up."""
        self.set_plane((0.0, 0.0, z), (0.0, 0.0, 1.0), stiffness, damping, slot=slot)

    def set_plane(self, point: Sequence[float], normal: Sequence[float], stiffness: float,
                  damping: float = 0.0, *, slot: int = 0) -> None:
        """Half space behind the plane through `point` (m) with outward `normal`;
        stiffness N/m, damping N*s/m while in contact."""
        from cinegen.device.contact_model import Plane  # noqa: PLC0415

        self.set_contact(slot, Plane(tuple(point), tuple(normal), stiffness, damping))

    def set_sphere(self, center: Sequence[float], radius: float, stiffness: float,
                   damping: float = 0.0, *, slot: int = 0) -> None:
        """Solid ball of `radius` (m) at `center` (m)."""
        from cinegen.device.contact_model import Sphere  # noqa: PLC0415

        self.set_contact(slot, Sphere(tuple(center), radius, stiffness, damping))

    def set_contact(self, slot: int, primitive) -> None:
        """Put `primitive` (contact_model.Plane / Sphere, None clears) in `slot` 0..3: sent
        now, then kept valid by the reader thread at the DBC's model period."""
        from cinegen.device import contact_model as cm  # noqa: PLC0415

        if not (0 <= int(slot) < cm.SLOTS):
            raise cm.ContactModelError(f"contact model: slot {slot} is outside 0..{cm.SLOTS - 1}")
        dev_protocol = getattr(self, "device_protocol", None)
        if dev_protocol is not None and dev_protocol < 3:
            raise cm.ContactModelError(f"contact model: the device speaks protocol {dev_protocol}; "
                                       "the local contact model needs protocol 3 firmware")
        model = dict(self._contact or {})  # copy-on-write: the reader thread iterates the old one
        if primitive is None:
            model.pop(int(slot), None)
        else:
            model[int(slot)] = primitive
        self._contact = model
        self._send_contact(int(slot), primitive)

    def set_contact_model(self, model: dict) -> None:
        """Replace the whole model (slot -> primitive): a slot that changed is sent by the
        reader thread at the model's period (a loop may call this every tick); a slot
        left out is cleared on the device at once, and a new one sent at once (a contact
        that begins is rendered from the next tick, not up to a period later)."""
        from cinegen.device import contact_model as cm  # noqa: PLC0415

        bad = [k for k in model if not (isinstance(k, int) and 0 <= k < cm.SLOTS)]
        if bad:
            raise cm.ContactModelError(f"contact model: slot {bad[0]} is outside 0..{cm.SLOTS - 1}")
        old = self._contact or {}
        self._contact = dict(model)
        for slot in sorted(old.keys() - model.keys()):
            self._send_contact(slot, None)
        for slot in sorted(model.keys() - old.keys()):
            self._send_contact(slot, model[slot])

    def clear_contact(self, slot: int | None = None) -> None:
        """Remove one slot (or every one) from the device's model."""
        slots = list((self._contact or {}).keys()) if slot is None else [slot]
        for s in slots:
            self.set_contact(s, None)

    def contact_model(self) -> dict:
        """slot -> primitive the host keeps on the device."""
        return dict(self._contact or {})

    def _contact_validity(self) -> float:
        from cinegen.device import contact_model as cm  # noqa: PLC0415

        period = cm.PERIOD_TICKS["classic" if getattr(self, "_fd", None) is False else "fd"] * 1e-3
        return min(cm.MAX_VALIDITY, max(cm.DEFAULT_VALIDITY, 2.0 * len(self._contact or {}) * period))

    def _send_contact(self, slot: int, primitive) -> None:
        from cinegen.device import contact_model as cm  # noqa: PLC0415

        self._contact_seq = (self._contact_seq + 1) % 65536
        fd = getattr(self, "_fd", None) is not False
        for name, signals in cm.frames(slot, primitive, self._contact_seq, fd, self._contact_validity()):
            self._send(name, signals)
        st = getattr(self, "_state", None)
        self._contact_tick = st.seq if st is not None else None

    def _refresh_contact(self, state) -> None:
        """Reader thread, every state: the next slot once per model period."""
        from cinegen.device import contact_model as cm  # noqa: PLC0415

        model = self._contact
        if not model or state.state not in ("forces_enabled", "calibration_drive"):
            return
        period = cm.PERIOD_TICKS["classic" if getattr(self, "_fd", None) is False else "fd"]
        if self._contact_tick is not None:
            since = (state.seq - self._contact_tick) % 65536  # ticks since the last model frame
            if since < period:
                return
            if (self._seq - state.wrench_seq) % 65536 > LINK_BEHIND_WRENCHES and since < 500.0 * self._contact_validity():
                # the device has not caught up with our wrenches (a link slower than what we
                # send, e.g. QEMU's UART): a refresh now would queue behind them. It waits, but
                # never past half the model's validity (in ticks), so the wait alone cannot let
                # the model expire, and a slow link gets a refresh every half validity
                self.stats.refresh_deferred += 1
                return
        slots = sorted(model)
        self._contact_next = (self._contact_next + 1) % len(slots)
        slot = slots[self._contact_next]
        self._send_contact(slot, model[slot])
        self._contact_tick = state.seq

    # --- DRD-like position control ------------------------------------------------------------
    def hold(self, position: Sequence[float] | None = None, gains=MOVE_GAINS) -> None:
        """Keep the platform at `position` (m; default: where it is) until `release()`.
        Needs forces enabled; the PD force stays inside the firmware's limits."""
        target = np.array(self.state.position if position is None else position, dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise ValueError(f"position must be 3 finite numbers (m), got {position!r}")
        self.release()
        kp, kd = gains
        holder = {"target": target}

        def loop(st):
            f = kp * (holder["target"] - st.position) - kd * st.velocity
            self.send_wrench(f, np.zeros(3))

        holder["loop"] = loop
        self._holder = holder
        self.add_listener(loop)

    def release(self) -> None:
        """Stop `hold`/`move_to`: zero force, the device back to the caller's commands."""
        h, self._holder = self._holder, None
        if h is not None:
            self.remove_listener(h["loop"])
            self.send_wrench(np.zeros(3), np.zeros(3))

    def move_to(self, position: Sequence[float], *, tolerance: float = 1e-3, timeout: float = 3.0,
                gains=MOVE_GAINS) -> np.ndarray:
        """Drive the platform to `position` (m) and keep holding it there (like drdMoveToPos
        followed by drdHold); returns the position reached, or raises DeviceError after
        `timeout` s of device time without settling within `tolerance` m."""
        from cinegen.device.client import DeviceError  # noqa: PLC0415

        target = np.asarray(position, dtype=float)
        self.hold(target, gains)
        done = threading.Event()
        t_end = self.state.device_time + timeout

        def watch(st):
            if np.linalg.norm(st.position - target) < tolerance and np.linalg.norm(st.velocity) < 0.01:
                done.set()
            elif st.device_time > t_end:
                done.set()

        self.add_listener(watch)
        try:
            done.wait(timeout * 20 + 5.0)  # device time may run slower than the wall clock
        finally:
            self.remove_listener(watch)
        st = self.state
        err = float(np.linalg.norm(st.position - target))
        if err >= tolerance:
            raise DeviceError(f"{self.url}: move_to {np.round(target * 1e3, 2).tolist()} mm stopped "
                              f"{err * 1e3:.2f} mm away after {timeout:g} s (state {st.state}; forces "
                              f"enabled? held by a hand?)")
        return st.position.copy()
