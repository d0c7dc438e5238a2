"""The robot side of a teleop session: what the operator's loop sends and what it gets back.

The teleop tick is a pipeline of stages (docs/teleop-stages.md):

    hand -> mapping -> robot side -> reaction -> contact model -> device output

This module fixes the one boundary that may cross a process or a network: the robot side.
The operator's loop calls `command()` once per tick with where the operator wants the
tool, and reads `state()`, the newest robot state it has. Nothing here blocks on the
robot: an in-process kinematic robot answers within `command()`, a remote one (Zenoh,
docs/teleop-network.md) answers when its state arrives, a real robot's driver when its
controller does. A caller tells them apart only by `RobotState.t` and `command_seq`.

The same three types serve the device-side contact model (the device renders
`ContactPrimitive`s itself, #20), model-mediated teleoperation (a remote robot estimates
them and sends them, #19) and the compiled loop (the same fields as plain structs, #23).
All quantities are SI, in the robot's world frame unless said.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from enum import Enum

import numpy as np


class RobotStatus(str, Enum):
    """What the robot side is doing; every status but `TRACKING` means it is not moving
    toward the operator's command, and says why in `RobotState.reason`."""

    TRACKING = "tracking"  # following the commands
    HOLDING = "holding"  # still, by its own rule (operator silent, stale command, told to)
    LIMITED = "limited"  # following, but a speed/force/torque limit of its own cut the motion
    FAULT = "fault"  # stopped; needs the robot side's own recovery


@dataclass(frozen=True)
class RobotCommand:
    """Where the operator wants the driven link, one per operator tick.

    `seq` increases by one per command (mod 2**32); `t` is the operator's clock (s) when
    the command was made. A robot side discards a command whose seq is not newer than the
    last one it used, or whose age exceeds its own staleness bound."""

    seq: int
    t: float
    pose: np.ndarray  # (7,) position (m) + quaternion (x, y, z, w) of the driven link
    twist: np.ndarray | None = None  # (6,) feed-forward velocity of the target (m/s, rad/s)
    joints: np.ndarray | None = None  # (nq,) joint-space target instead of / besides the pose
    clutched: bool = False  # the operator is indexing: hold the last target
    # over a network: who sent it (a robot endpoint obeys one operator at a time) and
    # whether it is that operator's last (it hands control back); in-process, unused
    operator: str = ""
    release: bool = False
    # in-process only: the mapping's pinocchio SE3 of `pose`, which an in-process robot
    # uses as it is (a quaternion round trip changes last digits, and the conversion costs
    # the 1 kHz loop more than the solver's bookkeeping); never sent, a remote side reads `pose`
    target: object = None
    # s of operator time since the previous command (the period, more after a late tick):
    # the in-process robot's kinematics step by it; a robot with a clock of its own ignores it
    dt: float | None = None


@dataclass(frozen=True)
class ContactPrimitive:
    """A local contact model, in the frame it is given in (robot world on the robot side,
    device frame once mapped): the half-space n . (x - p) >= 0 for a plane, the outside
    of a sphere of `radius` around p. The renderer pushes back with
    stiffness * penetration + damping * penetration rate, along n (plane) or radially."""

    kind: str  # "plane" | "sphere"
    point: np.ndarray  # (3,) a point of the plane, or the sphere's centre
    normal: np.ndarray | None = None  # (3,) unit, plane only: points out of the obstacle
    radius: float = 0.0  # m, sphere only
    stiffness: float = 0.0  # N/m
    damping: float = 0.0  # N·s/m
    friction: float = 0.0  # Coulomb coefficient (0: frictionless)


@dataclass(frozen=True)
class RobotState:
    """The newest thing the robot side knows about itself.

    `t` is the robot side's clock at measurement and `command_seq` the last command it
    applied: the operator's loop derives the round trip and the staleness from them. The
    optional fields are what a side can offer: an in-process kinematic model has the
    solver's conditioning and the proxy's contacts; a simulated or real robot a measured
    wrench from its force/torque sensor and possibly an estimated contact model."""

    t: float
    command_seq: int
    q: np.ndarray  # (nq,)
    tool: np.ndarray  # (7,) the driven link's pose, as RobotCommand.pose
    status: RobotStatus = RobotStatus.TRACKING
    reason: str = ""  # why, when status is not TRACKING (shown to the operator)
    dq: np.ndarray | None = None  # (nv,)
    tool_twist: np.ndarray | None = None  # (6,) linear, angular (world axes)
    wrench: np.ndarray | None = None  # (6,) measured at the tool, world axes, force then torque
    sigma_min: float | None = None  # conditioning of the driven task (solver's, if it ran one)
    min_direction: np.ndarray | None = None  # (k,) task-space direction of sigma_min
    contacts: tuple = ()  # cinegen.haptics.contact.Contact, in-process sides only
    contact_model: tuple[ContactPrimitive, ...] = field(default_factory=tuple)  # robot world frame
    tool_se3: object = None  # in-process sides only: the pinocchio SE3 of `tool` (see RobotCommand.target)


class RobotEndpoint(abc.ABC):
    """The robot a teleop session drives. Subclasses: the in-process kinematic robot,
    the client of a remote `cinegen robot` endpoint, or a real robot's driver.

    Rules every implementation keeps:
    - `command()` never blocks for the robot (a network send at most);
    - `state()` returns at once: the newest state, or the one from before if none came;
    - the robot side is safe alone: it holds still when commands stop coming (its own
      timeout), refuses stale or out-of-order commands, and limits speed and force itself;
      the operator's loop never has to be right for the robot to be safe;
    - `close()` leaves the robot holding, and is idempotent.
    """

    @abc.abstractmethod
    def command(self, cmd: RobotCommand) -> None:
        """Hand the robot side the operator's newest target."""

    @abc.abstractmethod
    def state(self) -> RobotState:
        """The newest robot state known here."""

    def feedback_gain(self) -> float:
        """How much of the reaction to this side's state the operator should feel, in
        [0, 1], asked once per tick: 1 for a side that is always current (in-process); a
        remote side fades it out while its robot is silent (cinegen.teleop.net.fade)."""
        return 1.0

    def close(self) -> None:
        """Stop commanding; the robot holds where it is."""

    def __enter__(self) -> "RobotEndpoint":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def pose7(se3) -> np.ndarray:
    """A pinocchio SE3 as the (7,) pose of RobotCommand/RobotState: xyz + quaternion xyzw."""
    import pinocchio as pin

    return np.asarray(pin.SE3ToXYZQUAT(se3), dtype=float)


def se3(pose: np.ndarray):
    """The inverse of `pose7`."""
    import pinocchio as pin

    return pin.XYZQUATToSE3(np.asarray(pose, dtype=float))


SEQ_MOD = 2**32


def seq_newer(seq: int, last: int | None) -> bool:
    """Whether command `seq` comes after `last` (mod 2**32, half the range ahead): what a
    robot side checks before it uses a command. None: nothing used yet, any seq is new."""
    if last is None:
        return True
    d = (int(seq) - int(last)) % SEQ_MOD
    return 0 < d < SEQ_MOD // 2
