"""The wire's payloads (cinegen.teleop.net.wire): every message rosbags writes is decoded by
a second, independent CDR implementation (pycdr2, the IDL layer of Cyclone DDS's Python
binding), with the ROS 2 message layouts written here from their .msg definitions; and
hypothesis round trips through the module's own decoders."""

from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from pycdr2 import IdlStruct
from pycdr2.types import float64, int32, sequence, uint8, uint32

from cinegen.teleop.net import wire
from cinegen.teleop.robot_side import ContactPrimitive, RobotCommand, RobotState, RobotStatus


# --- the ROS 2 layouts (builtin_interfaces, std_msgs, geometry_msgs, sensor_msgs, diagnostic_msgs)
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header
    pose: Pose


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Wrench(IdlStruct, typename="geometry_msgs::msg::dds_::Wrench_"):
    force: Vector3
    torque: Vector3


@dataclass
class WrenchStamped(IdlStruct, typename="geometry_msgs::msg::dds_::WrenchStamped_"):
    header: Header
    wrench: Wrench


@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header
    name: sequence[str]
    position: sequence[float64]
    velocity: sequence[float64]
    effort: sequence[float64]


@dataclass
class KeyValue(IdlStruct, typename="diagnostic_msgs::msg::dds_::KeyValue_"):
    key: str
    value: str


@dataclass
class DiagnosticStatus(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticStatus_"):
    level: uint8
    name: str
    message: str
    hardware_id: str
    values: sequence[KeyValue]


# cinegen_msgs, written here from host/teleop/net/cinegen_msgs/msg/*.msg
@dataclass
class ContactPrimitiveMsg(IdlStruct, typename="cinegen_msgs::msg::dds_::ContactPrimitive_"):
    kind: uint8
    point: Point
    normal: Vector3
    radius: float64
    stiffness: float64
    damping: float64
    friction: float64


@dataclass
class ContactModelMsg(IdlStruct, typename="cinegen_msgs::msg::dds_::ContactModel_"):
    header: Header
    primitives: sequence[ContactPrimitiveMsg]


# --- strategies -------------------------------------------------------------------------------
finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
times = st.integers(min_value=0, max_value=2**31 - 1).flatmap(
    lambda s: st.integers(min_value=0, max_value=999_999_999).map(lambda ns: s + ns * 1e-9))
seqs = st.integers(min_value=0, max_value=2**32 - 1)
vec = lambda n: st.lists(finite, min_size=n, max_size=n).map(np.array)  # noqa: E731


def _stamp_ns(t: float) -> int:
    return int(round(t * 1e9))


operators = st.one_of(st.just(""), st.from_regex(r"\A[A-Za-z0-9_.@:-]{1,64}\Z"))


@settings(max_examples=200, deadline=None)
@given(seq=seqs, t=times, pose=vec(7), clutched=st.booleans(), operator=operators, release=st.booleans())
def test_command_pose_decodes_with_an_independent_cdr(seq, t, pose, clutched, operator, release):
    cmd = RobotCommand(seq=seq, t=t, pose=pose, clutched=clutched, operator=operator, release=release)
    data = wire.encode_command_pose(cmd)
    msg = PoseStamped.deserialize(data)
    assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == _stamp_ns(t)
    assert msg.header.frame_id == (f"world;seq={seq}" + (f";op={operator}" if operator else "")
                                   + (";clutched" if clutched else "") + (";release" if release else ""))
    p, o = msg.pose.position, msg.pose.orientation
    assert [p.x, p.y, p.z, o.x, o.y, o.z, o.w] == pose.tolist()
    # and back through our own decoder
    back = wire.decode_command_pose(data)
    assert (back.seq, back.clutched, back.operator, back.release) == (seq, clutched, operator, release)
    assert back.pose.tolist() == pose.tolist()
    assert _stamp_ns(back.t) == _stamp_ns(t)
    # the independent encoder's bytes decode the same with ours
    assert wire.decode_command_pose(msg.serialize()).pose.tolist() == pose.tolist()


@settings(max_examples=100, deadline=None)
@given(seq=seqs, t=times, q=st.integers(min_value=1, max_value=9).flatmap(vec))
def test_command_joints_decode(seq, t, q):
    cmd = RobotCommand(seq=seq, t=t, pose=np.zeros(7), joints=q)
    data = wire.encode_command_joints(cmd)
    msg = JointState.deserialize(data)
    assert list(msg.position) == q.tolist() and msg.name == [f"q{i}" for i in range(q.size)]
    assert msg.header.frame_id == f"world;seq={seq}"
    back = wire.decode_command_joints(data, pose=np.arange(7.0))
    assert back.joints.tolist() == q.tolist() and back.seq == seq


statuses = st.sampled_from(list(RobotStatus))
text = st.text(alphabet=st.characters(codec="utf-8", exclude_characters="\x00"), max_size=40)


@settings(max_examples=150, deadline=None)
@given(t=times, ack=seqs, q=st.integers(min_value=1, max_value=9).flatmap(vec), tool=vec(7), w=vec(6),
       status=statuses, reason=text)
def test_state_messages_decode_with_an_independent_cdr(t, ack, q, tool, w, status, reason):
    state = RobotState(t=t, command_seq=ack, q=q, tool=tool, status=status, reason=reason, dq=-q, wrench=w)
    parts = wire.encode_state(state, "puma", effort=2 * q, values={"stale": 3})
    js = JointState.deserialize(parts["joints"])
    assert js.header.frame_id == f"world;ack={ack}"
    assert js.header.stamp.sec * 1_000_000_000 + js.header.stamp.nanosec == _stamp_ns(t)
    assert list(js.position) == q.tolist() and list(js.velocity) == (-q).tolist() and list(js.effort) == (2 * q).tolist()
    ps = PoseStamped.deserialize(parts["tool"])
    p, o = ps.pose.position, ps.pose.orientation
    assert [p.x, p.y, p.z, o.x, o.y, o.z, o.w] == tool.tolist()
    ws = WrenchStamped.deserialize(parts["wrench"])
    f, tq = ws.wrench.force, ws.wrench.torque
    assert [f.x, f.y, f.z, tq.x, tq.y, tq.z] == w.tolist()
    ds = DiagnosticStatus.deserialize(parts["status"])
    assert ds.level == {"tracking": 0, "limited": 1, "holding": 1, "fault": 2}[status.value]
    assert ds.message == reason and ds.hardware_id == "puma"
    values = {kv.key: kv.value for kv in ds.values}
    assert values["status"] == status.value and int(values["ack"]) == ack and values["stale"] == "3"
    back = wire.state_from_parts(parts["joints"], parts["tool"], parts["wrench"], parts["status"])
    assert back.command_seq == ack and back.status == status and back.reason == reason
    assert back.q.tolist() == q.tolist() and back.tool.tolist() == tool.tolist() and back.wrench.tolist() == w.tolist()


def test_a_wrench_from_another_instant_is_not_used():
    a = RobotState(t=1.0, command_seq=1, q=np.zeros(2), tool=np.r_[0, 0, 0, 0, 0, 0, 1.0], wrench=np.ones(6))
    b = RobotState(t=1.001, command_seq=2, q=np.ones(2), tool=np.r_[0, 0, 0, 0, 0, 0, 1.0])
    pa, pb = wire.encode_state(a, "r"), wire.encode_state(b, "r")
    assert wire.state_from_parts(pb["joints"], pb["tool"], pa["wrench"], pb["status"]).wrench is None


@settings(max_examples=300, deadline=None)
@given(data=st.binary(max_size=300))
def test_garbage_is_a_wire_error_never_a_crash(data):
    for decode in (wire.decode_command_pose, wire.decode_joints, wire.decode_tool, wire.decode_wrench,
                   wire.decode_status, wire.decode_contact_model):
        try:
            decode(data)
        except wire.WireError:
            pass


@pytest.mark.parametrize("operator", ["a" * 65, "al ice", "bob;release", "é"])
def test_an_operator_id_outside_its_alphabet_or_length_is_refused_when_sent(operator):
    with pytest.raises(wire.WireError, match="operator id"):
        wire.encode_command_pose(RobotCommand(seq=1, t=0.0, pose=np.zeros(7), operator=operator))


def test_a_tag_with_its_parts_out_of_order_is_a_wire_error():
    cmd = RobotCommand(seq=1, t=0.0, pose=np.array([0, 0, 0, 0, 0, 0, 1.0]))
    good = wire.encode_command_pose(cmd)
    msg = PoseStamped.deserialize(good)
    msg.header.frame_id = "world;seq=1;release;op=alice"  # release must come last
    with pytest.raises(wire.WireError, match="in that order"):
        wire.decode_command_pose(msg.serialize())


def test_a_state_tag_is_not_a_command():
    s = RobotState(t=1.0, command_seq=3, q=np.zeros(1), tool=np.r_[0, 0, 0, 0, 0, 0, 1.0])
    with pytest.raises(wire.WireError, match="seq"):
        wire.decode_command_pose(wire.encode_state(s, "r")["tool"])


def test_key_expressions_are_versioned_and_checked():
    k = wire.Keys("puma")
    assert k.cmd_pose == "cinegen/v1/puma/cmd/pose" and k.state_all == "cinegen/v1/puma/state/**"
    for bad in ("a/b", "*", "", "x y"):
        with pytest.raises(wire.WireError, match="key expression"):
            wire.Keys(bad)


# --- the contact model (cinegen_msgs/msg/ContactModel) ----------------------------------------
positive = st.floats(min_value=0.0, max_value=1e6, allow_nan=False, allow_infinity=False)
unit_ish = st.lists(st.floats(min_value=-1.0, max_value=1.0, allow_nan=False), min_size=3, max_size=3).filter(
    lambda v: np.linalg.norm(v) > 1e-3).map(np.array)
planes = st.builds(lambda p, n, k, b, mu: ContactPrimitive("plane", p, n, stiffness=k, damping=b, friction=mu),
                   vec(3), unit_ish, positive, positive, positive)
spheres = st.builds(lambda p, r, k, b: ContactPrimitive("sphere", p, None, radius=r, stiffness=k, damping=b),
                    vec(3), st.floats(min_value=1e-6, max_value=10.0), positive, positive)


@settings(max_examples=200, deadline=None)
@given(t=times, ack=seqs, prims=st.lists(st.one_of(planes, spheres), max_size=6))
def test_contact_model_decodes_with_an_independent_cdr(t, ack, prims):
    data = wire.encode_contact_model(t, ack, prims)
    msg = ContactModelMsg.deserialize(data)
    assert msg.header.frame_id == f"world;ack={ack}"
    assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == _stamp_ns(t)
    assert len(msg.primitives) == len(prims)
    for m, p in zip(msg.primitives, prims):
        assert m.kind == (0 if p.kind == "plane" else 1)  # PLANE=0, SPHERE=1 of the .msg
        assert [m.point.x, m.point.y, m.point.z] == p.point.tolist()
        assert (m.radius, m.stiffness, m.damping, m.friction) == (p.radius, p.stiffness, p.damping, p.friction)
        if p.kind == "plane":  # sent unit length
            n = np.array([m.normal.x, m.normal.y, m.normal.z])
            assert n == pytest.approx(p.normal / np.linalg.norm(p.normal), abs=1e-12)
        else:
            assert (m.normal.x, m.normal.y, m.normal.z) == (0.0, 0.0, 0.0)
    t2, ack2, back = wire.decode_contact_model(data)
    assert _stamp_ns(t2) == _stamp_ns(t) and ack2 == ack
    assert [(b.kind, b.point.tolist(), b.radius, b.stiffness) for b in back] == \
        [(p.kind, p.point.tolist(), p.radius, p.stiffness) for p in prims]
    # the independent encoder's bytes decode the same with ours
    assert len(wire.decode_contact_model(msg.serialize())[2]) == len(prims)


def test_an_empty_model_is_a_valid_message_no_contact():
    data = wire.encode_contact_model(2.5, 9, ())
    msg = ContactModelMsg.deserialize(data)
    assert msg.primitives == [] and msg.header.frame_id == "world;ack=9"
    assert wire.decode_contact_model(data) == (2.5, 9, ())


def _model_bytes(**change) -> bytes:
    fields = dict(kind=0, point=Point(0.0, 0.0, 0.0), normal=Vector3(0.0, 0.0, 1.0), radius=0.0, stiffness=1e4,
                  damping=60.0, friction=0.0)
    fields.update(change)
    header = Header(Time(1, 0), change.pop("frame_id", "world;ack=1"))
    fields.pop("frame_id", None)
    return ContactModelMsg(header, [ContactPrimitiveMsg(**fields)]).serialize()


@pytest.mark.parametrize("change, match", [
    (dict(kind=2), "kind 2"),
    (dict(normal=Vector3(0.0, 0.0, 0.0)), "non-zero normal"),
    (dict(point=Point(float("nan"), 0.0, 0.0)), "finite"),
    (dict(stiffness=-1.0), ">= 0"),
    (dict(damping=float("inf")), ">= 0"),
    (dict(kind=1, radius=0.0), "radius > 0"),
    (dict(frame_id="world;seq=1"), "ack=N"),
])
def test_a_bad_model_from_another_implementation_is_a_wire_error(change, match):
    assert wire.decode_contact_model(_model_bytes())[2][0].stiffness == 1e4  # the unchanged one is fine
    with pytest.raises(wire.WireError, match=match):
        wire.decode_contact_model(_model_bytes(**change))


def test_a_bad_primitive_is_refused_when_sent():
    with pytest.raises(wire.WireError, match="kind"):
        wire.encode_contact_model(0.0, 0, [ContactPrimitive("cone", np.zeros(3))])
    with pytest.raises(wire.WireError, match="normal"):
        wire.encode_contact_model(0.0, 0, [ContactPrimitive("plane", np.zeros(3), None, stiffness=1.0)])


def test_the_msg_files_are_what_the_type_store_holds():
    """The .msg text a ROS 2 package takes is the one registered (one source of truth)."""
    text = (wire.MSG_DIR / "ContactModel.msg").read_text()
    assert "ContactPrimitive[] primitives" in text and "std_msgs/Header header" in text
    store = wire.typestore()
    assert wire.CONTACT_MODEL in store.types and wire.CONTACT_PRIMITIVE in store.types
    assert store.types[wire.CONTACT_PRIMITIVE].PLANE == 0 and store.types[wire.CONTACT_PRIMITIVE].SPHERE == 1
