"""Teleop settings: one robot's mapping and session fields, and the per-robot settings file."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cinegen.errors import CinegenError
from cinegen.haptics.forces import SingularityResistance, WorkspaceBarrier
from cinegen.haptics.mapping import MappingSettings


class TeleopError(CinegenError):
    """Bad teleoperation set-up (robot without a drivable link, bad settings)."""



@dataclass
class TeleopSettings:
    mapping: MappingSettings = field(default_factory=MappingSettings)
    link: int | None = None  # RAFF link the device drives; default: first device constraint
    axes: str | None = None  # task axes ("xyz", "xyz rx ry rz"); default from the robot's mobility
    coupling_stiffness: float = 1500.0  # N/m robot side (x scale^2 at the device)
    coupling_damping: float = 10.0  # N·s/m robot side
    rot_stiffness: float = 2.0  # N·m/rad
    torque_scale: float = 0.05  # joystick N·m per robot N·m
    max_force: float = 10.0  # N, device continuous force range
    max_torque: float = 0.2  # N·m, joystick
    passivity: bool = True
    predict_delay: bool = True
    port_mass: float = 0.3  # kg at the device handle (bounds the damper under delay); the sim's: 0.29
    singularity: SingularityResistance = field(default_factory=SingularityResistance)
    actuator_load: bool = True
    joint_limits: bool = True
    workspace: WorkspaceBarrier = field(default_factory=WorkspaceBarrier)
    contacts: bool = True
    period: float = 1e-3
    # start: the robot is placed here before the first tick (file units, like RAFF: deg
    # for revolute joints, mm for prismatic ones); None: the file's q0, or, when q0 is
    # near a singularity and auto_start is on, the nearest well-conditioned configuration
    q_start: list | None = None
    auto_start: bool = True
    max_joint_speed: float = 3.0  # rad/s (m/s): the solver's answer is followed at most this fast
    max_device_damping: float = 10.0  # N·s/m at the handle: cap on the coupling and singularity dampers
    device_force_limit: float = 10.0  # N, the firmware's limit on host command + its gravity compensation
    force_ramp: float = 0.3  # s, forces fade in after start (nothing kicks the hand)
    # the device renders stage 5's primitives itself (protocol 3, #20); the reaction's
    # contact term then leaves the wrench, the host's passivity keeps the rest
    device_contact: bool = False
    # with device_contact, model-mediated teleoperation (#19, a remote robot that sends its
    # own contact model): the hand feels the device-rendered model alone, the coupling to
    # the robot's measured tool (stage 4's contact term, through the delayed loop) is off
    # in free motion too; the robot side's own limits keep it safe
    model_mediated: bool = False
    # the tick's solver tracking step: "python" (cinegen.raff.solver, the reference) or
    # "compiled" (the same step in C++, cinegen.raff.solver.compiled, and the proxy's
    # constrained step in C++, ProxyContact.use_compiled; built by make native)
    solver: str = "python"


_SCALAR_SETTINGS = ("link", "axes", "coupling_stiffness", "coupling_damping", "rot_stiffness", "torque_scale",
                    "max_force", "max_torque", "passivity", "predict_delay", "port_mass", "actuator_load",
                    "joint_limits", "contacts", "q_start", "auto_start", "max_joint_speed", "max_device_damping",
                    "device_force_limit", "force_ramp", "device_contact", "model_mediated")


def load_settings(path) -> TeleopSettings:
    """Per-robot settings from a .toml or .json file: a [mapping] table (see
    MappingSettings) and a [teleop] table with the scalar fields of TeleopSettings.
    Unknown keys are an error naming the known ones."""
    import json
    import tomllib
    from pathlib import Path

    from cinegen.haptics.mapping import MappingError

    path = Path(path)
    try:
        text = path.read_text()
        raw = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except OSError as exc:
        raise TeleopError(f"{path}: cannot read settings: {exc.strerror}") from None
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise TeleopError(f"{path}: {exc}") from None
    if not isinstance(raw, dict):
        raise TeleopError(f"{path}: expected [mapping] and [teleop] tables, got {type(raw).__name__}")
    unknown_top = sorted(set(raw) - {"mapping", "teleop"})
    if unknown_top:
        raise TeleopError(f"{path}: unknown tables {unknown_top}; expected [mapping] and [teleop]")
    settings = TeleopSettings()
    if "mapping" in raw:
        if not isinstance(raw["mapping"], dict):
            raise TeleopError(f"{path}: [mapping] must be a table")
        try:
            settings.mapping = MappingSettings(**raw["mapping"])
        except (TypeError, ValueError) as exc:
            raise MappingError(f"{path}: [mapping]: {exc}") from None
    tele = raw.get("teleop", {})
    if not isinstance(tele, dict):
        raise TeleopError(f"{path}: [teleop] must be a table")
    unknown = sorted(set(tele) - set(_SCALAR_SETTINGS))
    if unknown:
        raise TeleopError(f"{path}: [teleop]: unknown keys {unknown}; known: {list(_SCALAR_SETTINGS)}")
    for key, value in tele.items():
        setattr(settings, key, value)
    for key in ("coupling_stiffness", "coupling_damping", "rot_stiffness", "torque_scale", "max_force", "max_torque", "port_mass",
                "max_joint_speed", "max_device_damping", "device_force_limit", "force_ramp"):
        v = getattr(settings, key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (np.isfinite(v) and (v > 0 or (v == 0 and key not in ("max_force", "max_torque", "port_mass", "coupling_stiffness")))):
            raise TeleopError(f"{path}: [teleop] {key} must be a number > 0, got {v!r}")
    if settings.q_start is not None:
        qs = settings.q_start
        if not isinstance(qs, list) or not qs or not all(
                not isinstance(v, bool) and isinstance(v, (int, float)) and np.isfinite(v) for v in qs):
            raise TeleopError(f"{path}: [teleop] q_start must be a list of finite numbers (deg / mm), got {qs!r}")
    for key in ("passivity", "predict_delay", "actuator_load", "joint_limits", "contacts", "auto_start", "device_contact", "model_mediated"):
        if not isinstance(getattr(settings, key), bool):
            raise TeleopError(f"{path}: [teleop] {key} must be true or false, got {getattr(settings, key)!r}")
    if settings.model_mediated and not settings.device_contact:
        raise TeleopError(f"{path}: [teleop] model_mediated needs device_contact = true (the device renders the model)")
    if settings.link is not None and (isinstance(settings.link, bool) or not isinstance(settings.link, int)):
        raise TeleopError(f"{path}: [teleop] link must be an integer, got {settings.link!r}")
    if settings.axes is not None and not isinstance(settings.axes, str):
        raise TeleopError(f"{path}: [teleop] axes must be a string such as 'xyz', got {settings.axes!r}")
    return settings
