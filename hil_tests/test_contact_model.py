"""The local contact model over a device link (issue 20): a floor the firmware renders,
and its expiry when the host stops refreshing it while the rest of the host lives on
(wrench stream and heartbeats): the force holds for the validity, fades within the
firmware's 20 ms, and no fault is raised. Device time only (conftest.device_wait)."""

import numpy as np
import pytest

from conftest import device_wait, device_wait_for
from test_stream_and_safety import RawStates, _armed, _skip_if_the_host_fell_silent

requires = pytest.mark.requires
FADE = 0.020  # s, CG_CONTACT_FADE_S
K = 3000.0  # N/m: the floor of the expiry case


@requires("physics")
@pytest.mark.virtual_clock
def test_a_model_no_longer_refreshed_holds_for_its_validity_then_fades_without_a_fault(target, device, metric):
    from cinegen.protocol import codec

    _armed(target, device, (0.0, 0.0, 0.0))
    device_wait(device, 0.2)
    assert device.state.applied_force is not None, "needs the FD/serial state (applied force)"
    gravity = float(device.state.applied_force[2])
    floor_z = float(device.get_position()[2]) + 0.002
    timeout = device.read_param(420)  # heartbeat_timeout, s
    with RawStates(device) as held_phase:
        device.set_floor(floor_z, stiffness=K)
        device_wait(device, 0.3)
    _skip_if_the_host_fell_silent(target, device, held_phase.array(), timeout)
    held = float(device.state.applied_force[2]) - gravity
    # the platform settles where the hand balances the floor (static friction holds it
    # anywhere in a band): the law is checked at the depth the device itself reports
    law = K * (floor_z - float(device.get_position()[2]))
    assert held > 0.2 and abs(held - law) < 0.02 * law + 0.05, (held, law, device.faults.names)
    validity = device._contact_validity()
    contact_id = codec.frame_id("host_contact_fd", device.node_id, 0)
    last = {}

    def on_frame(frame_id, data, t, sent):
        if sent and frame_id == contact_id:
            last["wrench_seq"] = device._seq  # the wrench sent just before this model frame

    def echoed_past_the_last_model_frame():
        return 0 < (device.state.wrench_seq - last["wrench_seq"]) % 65536 < 32768

    device.raw_listeners.append(on_frame)
    with RawStates(device) as rec:
        device_wait(device, 0.05)
        device._refresh_contact = lambda state: None  # the model is no longer refreshed
        # on a saturated link (QEMU's UART under load: 20 wrenches behind seen in c23) the
        # last model frame arrives long after it was sent: wait for it on the device's clock
        assert device_wait_for(device, echoed_past_the_last_model_frame, 5.0), \
            f"the link did not deliver the last model frame in 5 s of device time ({device.stats.summary()})"
        device_wait(device, validity + FADE + 0.1)
    device.raw_listeners.remove(on_frame)
    rows = rec.array()
    _skip_if_the_host_fell_silent(target, device, rows, timeout)
    # When the last model frame reached the device, on its clock: frames arrive in order,
    # so after the state echoing the wrench sent before it, and by the one echoing the
    # next wrench (on QEMU's slow UART that is tens of ms after it was sent; on the
    # simulator a tick or two).
    echo = (rows[:, 3].astype(int) - last["wrench_seq"]) % 65536
    echo = np.where(echo > 32768, echo - 65536, echo)
    assert (echo >= 1).any(), "a wrench sent after the last model frame was echoed"
    arrived_after = float(rows[np.argmax(echo >= 0), 1])
    arrived_by = float(rows[np.argmax(echo >= 1), 1])
    t_lo, t_hi = rows[:, 1] - arrived_after, rows[:, 1] - arrived_by
    f = rows[:, 4] - gravity
    before = (t_hi > 0.002) & (t_lo < validity - 0.003)
    after = t_hi > validity + FADE + 0.003
    t_gone = float(t_hi[np.argmax(after)]) if after.any() else float("nan")
    metric("contact force gone after the last model frame reached the device",
           f"by {t_gone * 1e3:.0f} ms (validity {validity * 1e3:.0f} ms + fade {FADE * 1e3:.0f} ms; "
           f"arrival known to {(arrived_by - arrived_after) * 1e3:.0f} ms)")
    assert before.any() and after.any()
    assert np.all(np.abs(f[before] - held) < 0.1 * held + 0.05), "full contact force within the validity"
    assert np.all(np.abs(f[after]) < 0.05), "faded out"
    assert np.all(np.diff(f[(t_lo >= validity - 0.003) & (t_hi <= validity + FADE + 0.003)]) <= held / 10 + 0.05)
    assert device.device_state == "forces_enabled" and "heartbeat_timeout" not in device.faults.names


WALL_K = 5000.0  # N/m: the 5 N/mm wall of issue 20
LIGHT_HAND = 1.0  # N*s/m: the light grip (the simulator's hand has 5)


@requires("truth", "hand", "physics")
@pytest.mark.virtual_clock
@pytest.mark.sim_plant(hand_damping=LIGHT_HAND)
def test_a_light_hand_rests_on_a_device_rendered_5_n_per_mm_floor_without_oscillating(target, device, metric):
    """Issue 20's light-grip case: the hand (1 N*s/m) pulls 7 mm past a 5 N/mm floor the
    firmware renders; the platform (plant truth) comes to rest on it - no sustained
    oscillation (< 0.1 mm p-p) - and the hand carries k x the true depth."""
    truth = target.truth
    _armed(target, device, (0.0, 0.0, 0.0))
    device_wait(device, 0.3)
    start = np.asarray(truth.truth()["position"], float)
    free = np.asarray(truth.truth()["hand_force"], float)  # the compensation's residual, no contact
    gravity = float(device.state.applied_force[2])  # the firmware's own compensation, no contact
    floor = float(start[2]) - 0.003
    device.set_floor(floor, stiffness=WALL_K)
    for k in range(1, 31):  # the hand goes 7 mm below the floor over 0.3 s, then holds
        truth.set_hand_target(start - np.array([0.0, 0.0, (0.003 + 0.007) * k / 30]))
        device_wait(device, 0.01)
    device_wait(device, 0.5)
    z, fz, rendered = [], [], []
    for _ in range(200):  # the last 0.4 s, every 2 ms of device time
        device_wait(device, 0.002)
        t = truth.truth()
        z.append(t["position"][2])
        fz.append(t["hand_force"][2] - free[2])
        st = device.state  # what the firmware renders, against its own position
        rendered.append((st.applied_force[2] - gravity, WALL_K * (floor - st.position[2])))
    z, fz, rendered = np.array(z), np.array(fz), np.array(rendered)
    pp = float(z.max() - z.min())
    depth = floor - float(z.mean())
    metric("light hand on a 5 N/mm device floor: platform p-p (truth)", f"{pp * 1e3:.3f} mm (goal < 0.1)")
    metric("light hand on a 5 N/mm device floor: depth, hand force", f"{depth * 1e3:.2f} mm, {-fz.mean():.2f} N")
    assert device.device_state == "forces_enabled", device.faults.names
    assert 0.0002 < depth < 0.003, depth  # on the floor, not through it
    assert pp < 0.1e-3, f"{pp * 1e3:.3f} mm peak to peak"
    # the firmware renders the law exactly: k x its own depth (the echo of what the motors
    # exert, less its gravity compensation)
    np.testing.assert_allclose(rendered[:, 0], rendered[:, 1], rtol=0.02, atol=0.02)
    # the hand carries that push up, give or take what the drives' static friction holds
    # where the platform came to rest, in either direction (1.39..2.4 N of a 2.38 N law in
    # ten runs, 2.55 N of 2.36 in a fresh-clone run: the bound was one-sided). The band:
    # each arm's Coulomb torque (its bearing + the motor's brushes through the capstan)
    # over a lever along z of at least 0.4 x the upper arm at this pose, for three arms
    from cinegen.sim.params import SimParams  # noqa: PLC0415

    p = SimParams()  # the simulator's defaults (the case changes only the hand's damping)
    tau_c = p["arm_friction_coulomb"] + p["delta_motor.friction_coulomb"] * p["delta_ratio"]
    band = 3 * tau_c / (0.4 * p["upper_arm"])
    law = WALL_K * depth
    assert law - band - 0.05 < -fz.mean() < law + band + 0.05, (-fz.mean(), law, band)
