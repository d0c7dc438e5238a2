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
from cinegen.teleop.robot_side import RobotCommand, RobotState, RobotStatus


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
                   wire.decode_status):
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
