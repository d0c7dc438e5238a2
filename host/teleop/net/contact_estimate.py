"""The robot side's contact model (model-mediated teleoperation, Mitra & Niemeyer 2008).

What the robot endpoint sends on `state/contact_model`: each contact (or near contact)
between the driven link, or a link after it, and an obstacle, as a plane the TOOL POINT
meets. The plane's normal points out of the obstacle at the contact; it lies where the
tool point is when the touching point of the robot reaches the obstacle's surface:

    point = tool - d * n        (d: signed distance of the touching pair, < 0 inside)

so the tool's depth behind the plane, n . (point - tool), is the contact's penetration,
and stiffness * that depth is the contact force the robot feels. For a tool that touches
with its own point this is the obstacle's surface point; for a ball of radius r around
the tool point it is the face moved out by r. Stiffness and damping are the contact law:
the simulated robot's own (simrobot: contact_stiffness, contact_damping). A real robot's
driver would estimate them from its force/torque sensor and its penetration (k from the
slope of force against depth over the last contact, the plane from the contact points
and the force's direction) and answer RobotDriver.contact_model() with the result.

A contact counts from `margin` before touching, so the operator side has the plane before
the tool reaches it (the model is what makes a delayed contact feel stiff). At most
`slots` planes (the device renders 4), the deepest first; contacts whose normals are
within `merge_angle` of one already kept are the same face for the model and fold into it
(the deeper stays).
"""

from __future__ import annotations

import math

import numpy as np

from cinegen.teleop.robot_side import ContactPrimitive

DEFAULT_MARGIN = 0.01  # m before touching
SLOTS = 4
MERGE_ANGLE = math.radians(10.0)


def contact_planes(contacts, robot_side, tool_point, stiffness: float, damping: float, *,
                   margin: float = DEFAULT_MARGIN, slots: int = SLOTS,
                   merge_angle: float = MERGE_ANGLE) -> tuple[ContactPrimitive, ...]:
    """contacts: cinegen.haptics.contact.Contact (normal from a to b); robot_side(pair) ->
    "a" or "b", the side of the pair that is a link at or after the driven one when the
    other side is an obstacle, else None (the pair is not part of the model); tool_point:
    (3,) the driven point, world frame."""
    tool = np.asarray(tool_point, dtype=float)
    found = []
    for c in contacts:
        if not c.distance < margin:
            continue
        side = robot_side(c.pair)
        if side is None:
            continue
        n = -np.asarray(c.normal, dtype=float) if side == "a" else np.asarray(c.normal, dtype=float)
        found.append((float(c.distance), n))
    found.sort(key=lambda x: x[0])
    cos_merge = math.cos(merge_angle)
    kept: list[tuple[float, np.ndarray]] = []
    for d, n in found:
        if len(kept) == slots:
            break
        if any(float(n @ m) > cos_merge for _d, m in kept):
            continue
        kept.append((d, n))
    return tuple(ContactPrimitive("plane", tool - d * n, n, stiffness=float(stiffness), damping=float(damping))
                 for d, n in kept)
