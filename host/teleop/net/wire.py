"""The wire between the operator station and a robot endpoint: key expressions and payloads.

Every payload is a ROS 2 message in CDR (little endian, with its 4-byte encapsulation
header), serialized by `rosbags`, so that a ROS 2 system behind zenoh-bridge-ros2dds or
rmw_zenoh reads the keys as topics. docs/teleop-network.md is the reference; this module
is that table as code.

    cinegen/v1/<robot>/cmd/pose        geometry_msgs/msg/PoseStamped   operator -> robot
    cinegen/v1/<robot>/cmd/joints      sensor_msgs/msg/JointState      operator -> robot
    cinegen/v1/<robot>/state/joints    sensor_msgs/msg/JointState      robot -> operator
    cinegen/v1/<robot>/state/tool      geometry_msgs/msg/PoseStamped   robot -> operator
    cinegen/v1/<robot>/state/wrench    geometry_msgs/msg/WrenchStamped robot -> operator
    cinegen/v1/<robot>/state/status    diagnostic_msgs/msg/DiagnosticStatus robot -> operator
    cinegen/v1/<robot>/state/contact_model  cinegen_msgs/msg/ContactModel  robot -> operator

No standard message carries a contact primitive with its stiffness: cinegen_msgs (our
own, in ROS 2 .msg syntax in cinegen_msgs/msg/ next to this module) is registered with
rosbags' type store from those files.

ROS 2 headers have no sequence number, so ours rides in `header.frame_id` after the frame
name: "world;seq=17" on a command, "world;ack=17" on a state message (the last command the
robot applied). A command also names its operator ("world;seq=17;op=alice-3f2a", the
endpoint's one controller at a time) and may end in ";clutched" (the operator indexes) and
";release" (the operator's last command: it hands control back). `header.stamp` is the
sender's clock: the operator's for a command, the robot's for its state.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cinegen.errors import CinegenError
from cinegen.teleop.robot_side import ContactPrimitive, RobotCommand, RobotState, RobotStatus

VERSION = "v1"
PREFIX = f"cinegen/{VERSION}"
WORLD_FRAME = "world"

POSE = "geometry_msgs/msg/PoseStamped"
JOINTS = "sensor_msgs/msg/JointState"
WRENCH = "geometry_msgs/msg/WrenchStamped"
STATUS = "diagnostic_msgs/msg/DiagnosticStatus"
CONTACT_MODEL = "cinegen_msgs/msg/ContactModel"
CONTACT_PRIMITIVE = "cinegen_msgs/msg/ContactPrimitive"
MSG_DIR = Path(__file__).with_name("cinegen_msgs") / "msg"  # the .msg files a ROS 2 package takes as they are
_KINDS = ("plane", "sphere")  # ContactPrimitive.kind: PLANE=0, SPHERE=1

# status <-> diagnostic level (OK 0, WARN 1, ERROR 2, STALE 3)
_LEVEL = {RobotStatus.TRACKING: 0, RobotStatus.LIMITED: 1, RobotStatus.HOLDING: 1, RobotStatus.FAULT: 2}
_ROBOT_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_-]*$")
OPERATOR = r"[A-Za-z0-9_.@:-]{1,64}"  # an operator id: the user name and the Zenoh session id
_FRAME_TAG = re.compile(rf"^(?P<frame>[^;]*);(?P<key>seq|ack)=(?P<n>\d+)(?:;op=(?P<op>{OPERATOR}))?"
                        r"(?P<clutched>;clutched)?(?P<release>;release)?$")


class WireError(CinegenError):
    """A payload that is not what its key expression says (wrong type, bad header tag)."""


@dataclass(frozen=True)
class Keys:
    """The key expressions of one robot endpoint."""

    robot: str

    def __post_init__(self):
        if not _ROBOT_NAME.match(self.robot):
            raise WireError(f"robot name {self.robot!r} cannot be a key expression chunk: "
                            "use letters, digits, '_' and '-'")

    @property
    def base(self) -> str:
        return f"{PREFIX}/{self.robot}"

    @property
    def cmd_pose(self) -> str:
        return f"{self.base}/cmd/pose"

    @property
    def cmd_joints(self) -> str:
        return f"{self.base}/cmd/joints"

    @property
    def cmd_all(self) -> str:
        return f"{self.base}/cmd/**"

    @property
    def state_joints(self) -> str:
        return f"{self.base}/state/joints"

    @property
    def state_tool(self) -> str:
        return f"{self.base}/state/tool"

    @property
    def state_wrench(self) -> str:
        return f"{self.base}/state/wrench"

    @property
    def state_status(self) -> str:
        return f"{self.base}/state/status"

    @property
    def state_contact_model(self) -> str:
        return f"{self.base}/state/contact_model"

    @property
    def state_all(self) -> str:
        return f"{self.base}/state/**"


_store = None


def typestore():
    """The ROS 2 type store (Jazzy's message definitions; the types used here are the same
    in every ROS 2 release since Foxy)."""
    global _store
    if _store is None:
        from rosbags.typesys import Stores, get_typestore

        store = get_typestore(Stores.ROS2_JAZZY)
        store.register(own_types())
        _store = store
    return _store


def own_types() -> dict:
    """cinegen_msgs' types, parsed from the .msg files in MSG_DIR (rosbags' parser)."""
    from rosbags.typesys import get_types_from_msg

    types = {}
    for name in ("ContactPrimitive", "ContactModel"):
        types.update(get_types_from_msg((MSG_DIR / f"{name}.msg").read_text(), f"cinegen_msgs/msg/{name}"))
    return types


def _msg(name: str):
    return typestore().types[name]


def stamp(t: float):
    """Seconds -> builtin_interfaces/Time (sec, nanosec), nanosec in [0, 1e9)."""
    ns = int(round(t * 1e9))
    return _msg("builtin_interfaces/msg/Time")(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds(st) -> float:
    return st.sec + st.nanosec * 1e-9


def _header(t: float, frame_id: str):
    return _msg("std_msgs/msg/Header")(stamp=stamp(t), frame_id=frame_id)


@dataclass(frozen=True)
class Tag:
    """What a header's frame_id carries besides the frame name."""

    frame: str
    key: str  # "seq" (a command) or "ack" (a state)
    n: int
    operator: str = ""  # "" from a sender that names none (one anonymous operator)
    clutched: bool = False
    release: bool = False


def _tag(header) -> Tag:
    m = _FRAME_TAG.match(header.frame_id)
    if m is None:
        raise WireError(f"header.frame_id {header.frame_id!r} carries no ';seq=N' or ';ack=N' "
                        "(then ';op=ID', ';clutched', ';release', in that order)")
    return Tag(m["frame"], m["key"], int(m["n"]) & 0xFFFFFFFF, m["op"] or "", m["clutched"] is not None,
               m["release"] is not None)


def check_operator(operator: str) -> str:
    """An operator id as a command carries it ("" names none), or a WireError."""
    if operator and not re.fullmatch(OPERATOR, operator):
        raise WireError(f"operator id {operator!r}: use 1-64 of A-Z a-z 0-9 _ . @ : -")
    return operator


def _command_tag(cmd: RobotCommand, operator: str) -> str:
    check_operator(operator)
    return (f"{WORLD_FRAME};seq={cmd.seq & 0xFFFFFFFF}" + (f";op={operator}" if operator else "")
            + (";clutched" if cmd.clutched else "") + (";release" if cmd.release else ""))


def _pose_msg(pose: np.ndarray):
    p = np.asarray(pose, dtype=float)
    return _msg("geometry_msgs/msg/Pose")(
        position=_msg("geometry_msgs/msg/Point")(x=float(p[0]), y=float(p[1]), z=float(p[2])),
        orientation=_msg("geometry_msgs/msg/Quaternion")(x=float(p[3]), y=float(p[4]), z=float(p[5]), w=float(p[6])),
    )


def _pose7(pose) -> np.ndarray:
    p, o = pose.position, pose.orientation
    return np.array([p.x, p.y, p.z, o.x, o.y, o.z, o.w])


def _serialize(msg, typename: str) -> bytes:
    return bytes(typestore().serialize_cdr(msg, typename))


def _deserialize(data: bytes, typename: str):
    try:
        return typestore().deserialize_cdr(bytes(data), typename)
    except Exception as exc:  # rosbags raises a mix of struct/index/assertion errors on bad bytes
        raise WireError(f"not a {typename} in CDR ({len(data)} bytes): {exc}") from None


def _joint_names(n: int, names=None) -> list[str]:
    return list(names) if names is not None else [f"q{i}" for i in range(n)]


# --- commands ---------------------------------------------------------------------------------
def encode_command_pose(cmd: RobotCommand, t: float | None = None, operator: str | None = None) -> bytes:
    """t: the stamp (default cmd.t), e.g. the wall clock for a session's relative clock;
    operator: who sends it (default cmd.operator)."""
    tag = _command_tag(cmd, cmd.operator if operator is None else operator)
    return _serialize(_msg(POSE)(header=_header(cmd.t if t is None else t, tag), pose=_pose_msg(cmd.pose)), POSE)


def encode_command_joints(cmd: RobotCommand, names=None, t: float | None = None, operator: str | None = None) -> bytes:
    """The joint-space target of a command (its `joints`); velocity carries nothing."""
    if cmd.joints is None:
        raise WireError("the command has no joint target")
    q = np.asarray(cmd.joints, dtype=float)
    tag = _command_tag(cmd, cmd.operator if operator is None else operator)
    msg = _msg(JOINTS)(header=_header(cmd.t if t is None else t, tag), name=_joint_names(q.size, names), position=q,
                       velocity=np.zeros(0), effort=np.zeros(0))
    return _serialize(msg, JOINTS)


def _command_tag_of(msg) -> Tag:
    tag = _tag(msg.header)
    if tag.key != "seq":
        raise WireError(f"a command carries ';seq=N' in header.frame_id, got {msg.header.frame_id!r}")
    return tag


def decode_command_pose(data: bytes) -> RobotCommand:
    msg = _deserialize(data, POSE)
    tag = _command_tag_of(msg)
    return RobotCommand(seq=tag.n, t=seconds(msg.header.stamp), pose=_pose7(msg.pose), clutched=tag.clutched,
                        operator=tag.operator, release=tag.release)


def decode_command_joints(data: bytes, pose: np.ndarray) -> RobotCommand:
    """A joint command; `pose` fills RobotCommand.pose (the robot's own tool pose)."""
    msg = _deserialize(data, JOINTS)
    tag = _command_tag_of(msg)
    return RobotCommand(seq=tag.n, t=seconds(msg.header.stamp), pose=np.asarray(pose, dtype=float),
                        joints=np.array(msg.position, dtype=float), clutched=tag.clutched, operator=tag.operator,
                        release=tag.release)


# --- state ------------------------------------------------------------------------------------
def encode_state(state: RobotState, robot: str, names=None, effort=None, values: dict | None = None) -> dict[str, bytes]:
    """A state as its four messages, keyed by the last part of their key expression
    ("joints", "tool", "wrench" when the state has one, "status"). `effort`: joint
    torques (N·m, N) for JointState.effort; `values`: extra key/values of the status."""
    tag = f"{WORLD_FRAME};ack={state.command_seq & 0xFFFFFFFF}"
    q = np.asarray(state.q, dtype=float)
    out = {}
    out["joints"] = _serialize(_msg(JOINTS)(
        header=_header(state.t, tag), name=_joint_names(q.size, names), position=q,
        velocity=np.zeros(0) if state.dq is None else np.asarray(state.dq, dtype=float),
        effort=np.zeros(0) if effort is None else np.asarray(effort, dtype=float)), JOINTS)
    out["tool"] = _serialize(_msg(POSE)(header=_header(state.t, tag), pose=_pose_msg(state.tool)), POSE)
    if state.wrench is not None:
        w = np.asarray(state.wrench, dtype=float)
        vec = _msg("geometry_msgs/msg/Vector3")
        out["wrench"] = _serialize(_msg(WRENCH)(
            header=_header(state.t, tag),
            wrench=_msg("geometry_msgs/msg/Wrench")(force=vec(x=w[0], y=w[1], z=w[2]), torque=vec(x=w[3], y=w[4], z=w[5]))),
            WRENCH)
    kv = _msg("diagnostic_msgs/msg/KeyValue")
    pairs = [kv(key="status", value=state.status.value), kv(key="t", value=repr(float(state.t))),
             kv(key="ack", value=str(state.command_seq & 0xFFFFFFFF))]
    pairs += [kv(key=str(k), value=str(v)) for k, v in (values or {}).items()]
    out["status"] = _serialize(_msg(STATUS)(level=_LEVEL[state.status], name=f"cinegen/{robot}", message=state.reason,
                                            hardware_id=robot, values=pairs), STATUS)
    return out


@dataclass(frozen=True)
class StatusReport:
    """A decoded DiagnosticStatus of a robot endpoint."""

    t: float
    ack: int
    status: RobotStatus
    reason: str
    values: dict[str, str]


def decode_joints(data: bytes) -> tuple[float, int, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(t, ack, q, dq or None, effort or None) of a state/joints message."""
    msg = _deserialize(data, JOINTS)
    tag = _tag(msg.header)
    key, ack = tag.key, tag.n
    if key != "ack":
        raise WireError(f"a state carries ';ack=N' in header.frame_id, got {msg.header.frame_id!r}")
    dq = np.array(msg.velocity, dtype=float) if len(msg.velocity) else None
    eff = np.array(msg.effort, dtype=float) if len(msg.effort) else None
    return seconds(msg.header.stamp), ack, np.array(msg.position, dtype=float), dq, eff


def decode_tool(data: bytes) -> tuple[float, int, np.ndarray]:
    msg = _deserialize(data, POSE)
    return seconds(msg.header.stamp), _tag(msg.header).n, _pose7(msg.pose)


def decode_wrench(data: bytes) -> tuple[float, int, np.ndarray]:
    msg = _deserialize(data, WRENCH)
    f, tq = msg.wrench.force, msg.wrench.torque
    return seconds(msg.header.stamp), _tag(msg.header).n, np.array([f.x, f.y, f.z, tq.x, tq.y, tq.z])


def decode_status(data: bytes) -> StatusReport:
    msg = _deserialize(data, STATUS)
    values = {p.key: p.value for p in msg.values}
    try:
        status = RobotStatus(values["status"])
        t = float(values["t"])
        ack = int(values["ack"])
    except (KeyError, ValueError) as exc:
        raise WireError(f"status message without a valid status/t/ack value: {exc}") from None
    if not math.isfinite(t):
        raise WireError(f"status message with a non-finite time {t!r}")
    return StatusReport(t=t, ack=ack, status=status, reason=msg.message, values=values)


def state_from_parts(joints: bytes, tool: bytes | None, wrench: bytes | None, status: bytes | None) -> RobotState:
    """One RobotState from the newest message of each state key (the joint message rules
    t and the ack; a tool pose, wrench or status from another instant is not used)."""
    t, ack, q, dq, _eff = decode_joints(joints)
    pose = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    w = None
    st, reason = RobotStatus.TRACKING, ""
    if tool is not None:
        tt, _, p = decode_tool(tool)
        if tt == t:
            pose = p
    if wrench is not None:
        tw, _, ww = decode_wrench(wrench)
        if tw == t:
            w = ww
    if status is not None:
        rep = decode_status(status)
        st, reason = rep.status, rep.reason
    return RobotState(t=t, command_seq=ack, q=q, tool=pose, status=st, reason=reason, dq=dq, wrench=w)


# --- the contact model ------------------------------------------------------------------------
def _finite3(v, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.size != 3 or not np.all(np.isfinite(a)):
        raise WireError(f"contact primitive: {what} must be three finite numbers, got {v!r}")
    return a


def check_primitive(p: ContactPrimitive) -> ContactPrimitive:
    """A primitive as the wire carries it (plane normal made unit), or a WireError saying
    which value is wrong."""
    if p.kind not in _KINDS:
        raise WireError(f"contact primitive: kind {p.kind!r} is not one of {_KINDS}")
    point = _finite3(p.point, "point")
    law = (float(p.radius), float(p.stiffness), float(p.damping), float(p.friction))
    if not all(math.isfinite(x) and x >= 0.0 for x in law):
        raise WireError(f"contact primitive: radius, stiffness, damping, friction must be finite and >= 0, got {law}")
    normal = None
    if p.kind == "plane":
        n = _finite3(p.normal if p.normal is not None else (0.0, 0.0, 0.0), "normal")
        length = float(np.linalg.norm(n))
        if not length > 1e-9:
            raise WireError("contact primitive: a plane needs a non-zero normal (out of the obstacle)")
        normal = n / length
    elif not law[0] > 0.0:
        raise WireError("contact primitive: a sphere needs a radius > 0")
    return ContactPrimitive(p.kind, point, normal, radius=law[0], stiffness=law[1], damping=law[2], friction=law[3])


def encode_contact_model(t: float, ack: int, primitives=()) -> bytes:
    """The robot's contact model at `t` (its clock), robot world frame; () is "no contact"."""
    point, vec = _msg("geometry_msgs/msg/Point"), _msg("geometry_msgs/msg/Vector3")
    prim = _msg(CONTACT_PRIMITIVE)
    out = []
    for p in primitives:
        p = check_primitive(p)
        n = p.normal if p.normal is not None else np.zeros(3)
        out.append(prim(kind=_KINDS.index(p.kind), point=point(x=float(p.point[0]), y=float(p.point[1]), z=float(p.point[2])),
                        normal=vec(x=float(n[0]), y=float(n[1]), z=float(n[2])), radius=p.radius,
                        stiffness=p.stiffness, damping=p.damping, friction=p.friction))
    tag = f"{WORLD_FRAME};ack={ack & 0xFFFFFFFF}"
    return _serialize(_msg(CONTACT_MODEL)(header=_header(t, tag), primitives=out), CONTACT_MODEL)


def decode_contact_model(data: bytes) -> tuple[float, int, tuple[ContactPrimitive, ...]]:
    """(t, ack, primitives) of a state/contact_model message; a WireError for anything
    that is not a valid model (bad CDR, a tag that is not a state's, an unknown kind, a
    non-finite or negative value, a zero plane normal)."""
    msg = _deserialize(data, CONTACT_MODEL)
    tag = _tag(msg.header)
    if tag.key != "ack":
        raise WireError(f"a state carries ';ack=N' in header.frame_id, got {msg.header.frame_id!r}")
    prims = []
    for m in msg.primitives:
        if m.kind >= len(_KINDS):
            raise WireError(f"contact primitive: kind {m.kind} is not PLANE (0) or SPHERE (1)")
        kind = _KINDS[m.kind]
        n = m.normal
        prims.append(check_primitive(ContactPrimitive(
            kind, np.array([m.point.x, m.point.y, m.point.z]), np.array([n.x, n.y, n.z]) if kind == "plane" else None,
            radius=m.radius, stiffness=m.stiffness, damping=m.damping, friction=m.friction)))
    return seconds(msg.header.stamp), tag.n, tuple(prims)
