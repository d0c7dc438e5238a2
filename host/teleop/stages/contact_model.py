"""Stage 5, the contact model: the robot side's contacts as primitives in the device frame.

A device that renders contact itself (#20) needs a local model of it, updated every tick:
here, a plane at each of the in-process robot's proxy contacts. The plane passes through
the point of the device workspace that maps to the tool where the proxy holds it, with
the contact's normal (out of the obstacle) in device axes, and the coupling spring and
damper as the device feels them (times the mapping's impedance scale). For a contact at
the tool, the plane's force k_dev * (n . (p - x_hand)) n equals the contact term of the
reaction to first order; for a contact elsewhere on the robot it is the first-order model
of the constraint that contact puts on the tool's translation.

A robot side that estimates its own contact model (`RobotState.contact_model`, robot
world frame, #19) is mapped into the device frame the same way. The primitives replace
the reaction's `contact` term when the device renders them (`REPLACES`).
"""

from __future__ import annotations

import numpy as np

from cinegen.teleop.robot_side import ContactPrimitive, RobotState
from cinegen.teleop.settings import TeleopSettings

REPLACES = "contact"  # the reaction term a rendered model stands for


class ContactModel:
    def __init__(self, settings: TeleopSettings):
        self.settings = settings

    def primitives(self, state: RobotState, mapping, clutched: bool = False) -> tuple[ContactPrimitive, ...]:
        """The device-frame primitives for this state (none while indexing or in rate mode)."""
        if clutched or not (state.contacts or state.contact_model):
            return ()
        scale = mapping.impedance_scale
        s = self.settings
        if state.contact_model:
            return tuple(p for p in (self._to_device(c, mapping, scale) for c in state.contact_model) if p is not None)
        tool_dev = mapping.position_to_device(np.asarray(state.tool[:3], dtype=float))
        if tool_dev is None:
            return ()
        k = s.coupling_stiffness * scale
        b = min(s.coupling_damping * scale, s.max_device_damping)
        out = []
        for c in state.contacts:
            n = mapping.direction_to_device(-np.asarray(c.normal, dtype=float))  # Contact.normal: robot -> obstacle
            out.append(ContactPrimitive("plane", tool_dev, n / np.linalg.norm(n), stiffness=k, damping=b))
        return tuple(out)

    @staticmethod
    def _to_device(c: ContactPrimitive, mapping, scale: float) -> ContactPrimitive | None:
        p = mapping.position_to_device(c.point)
        if p is None:
            return None
        n = None if c.normal is None else mapping.direction_to_device(c.normal)
        return ContactPrimitive(c.kind, p, n, radius=c.radius / mapping.settings.scale,
                                stiffness=c.stiffness * scale, damping=c.damping * scale, friction=c.friction)


def plane_force(p: ContactPrimitive, position: np.ndarray, velocity: np.ndarray | None = None) -> np.ndarray:
    """What a renderer pushes on a point at `position` (device frame): zero outside the
    half-space's obstacle side, else stiffness * depth + damping * depth rate along n."""
    n = np.asarray(p.normal, dtype=float)
    depth = float(n @ (np.asarray(p.point, dtype=float) - np.asarray(position, dtype=float)))
    if depth <= 0.0:
        return np.zeros(3)
    rate = 0.0 if velocity is None else -float(n @ np.asarray(velocity, dtype=float))
    return max(0.0, p.stiffness * depth + p.damping * rate) * n


def without_rendered(terms: dict, primitives=(), mapping=None, whole: bool = False) -> dict:
    """The reaction terms left for the wrench when the device renders `primitives`
    (device frame): the contact term loses its force along the planes' normals (the
    device renders that part from its own position; sent twice it would double the
    wall's stiffness), its tangential force and its torque stay. A sphere's direction
    depends on where the hand is: with one in the model the whole contact force goes.
    No primitive (free motion, clutched): the terms unchanged. whole (model-mediated
    teleoperation): the contact term goes entirely, with or without primitives."""
    if whole and REPLACES in terms:
        out = dict(terms)
        out[REPLACES] = np.zeros(6)
        return out
    if not primitives or REPLACES not in terms:
        return dict(terms)
    out = dict(terms)
    w = np.array(terms[REPLACES], dtype=float)
    if any(p.kind != "plane" or p.normal is None for p in primitives):
        w[:3] = 0.0
    else:
        n = np.array([np.asarray(p.normal, dtype=float) for p in primitives])
        if mapping is not None:  # device axes -> robot axes (a rotation: v_rob = A v_dev)
            n = n @ mapping._align.T
        _, sv, vt = np.linalg.svd(n, full_matrices=False)
        basis = vt[sv > 1e-6 * max(float(sv[0]), 1e-300)]
        w[:3] -= basis.T @ (basis @ w[:3])
    out[REPLACES] = w
    return out


def device_model(primitives) -> dict:
    """slot -> cinegen.device.contact_model Plane/Sphere for the first 4 primitives, inside
    the protocol's ranges (stiffness and damping clipped; one out of reach is left out)."""
    from cinegen.device import contact_model as cm  # noqa: PLC0415

    out = {}
    for p in primitives:
        if len(out) == cm.SLOTS:
            break
        k = min(max(float(p.stiffness), 0.0), cm.MAX_STIFFNESS)
        b = min(max(float(p.damping), 0.0), cm.MAX_DAMPING)
        try:
            if p.kind == "plane":
                out[len(out)] = cm.Plane(tuple(p.point), tuple(p.normal), k, b)
            elif p.kind == "sphere":
                out[len(out)] = cm.Sphere(tuple(p.point), p.radius, k, b)
        except cm.ContactModelError:
            continue  # outside the device's coordinates: the wrench cannot render it either
    return out
