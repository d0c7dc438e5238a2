"""Small robots built directly in pinocchio, shaped like a RAFF Robot (link<N> frames,
q0, loops, devices, geometry_model()), for tests and benchmarks that must not depend on a
RAFF file."""

from dataclasses import dataclass, field

import coal
import numpy as np
import pinocchio as pin


@dataclass
class Obstacle:
    name: str
    placement: pin.SE3
    shape: object

    def coal_geometry(self):
        return self.shape


class _LinksByNumber:
    """Frames named link1, link2, ...: link k's frame and its parent joint."""

    def frame_of(self, link):
        return self.model.getFrameId(f"link{link}")

    def joint_of(self, link):
        return self.model.frames[self.frame_of(link)].parentJoint


@dataclass
class ArmRobot(_LinksByNumber):
    """3R arm: base yaw (z), shoulder (y), elbow (y); links 0.3 m + 0.3 m, tool link3."""

    model: pin.Model = None
    q0: np.ndarray = None
    loops: list = field(default_factory=list)
    devices: list = field(default_factory=list)
    actuated: np.ndarray = None
    radius: float = 0.02

    def __post_init__(self):
        m = pin.Model()
        j1 = m.addJoint(0, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([0, 0, 0.1])), "j1")
        m.appendBodyToJoint(j1, pin.Inertia(1.0, np.zeros(3), np.eye(3) * 0.01), pin.SE3.Identity())
        m.addFrame(pin.Frame("link1", j1, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
        j2 = m.addJoint(j1, pin.JointModelRY(), pin.SE3.Identity(), "j2")
        m.appendBodyToJoint(j2, pin.Inertia(1.5, np.array([0.15, 0, 0]), np.eye(3) * 0.01), pin.SE3.Identity())
        m.addFrame(pin.Frame("link2", j2, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
        j3 = m.addJoint(j2, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.3, 0, 0])), "j3")
        m.appendBodyToJoint(j3, pin.Inertia(1.0, np.array([0.15, 0, 0]), np.eye(3) * 0.01), pin.SE3.Identity())
        m.addFrame(pin.Frame("link3", j3, 0, pin.SE3(np.eye(3), np.array([0.3, 0, 0])), pin.FrameType.OP_FRAME))
        m.lowerPositionLimit[:] = [-3.0, -2.0, -2.6]
        m.upperPositionLimit[:] = [3.0, 2.0, 2.6]
        m.effortLimit[:] = [40.0, 40.0, 20.0]
        self.model = m
        self.q0 = np.array([0.0, -0.4, 1.2])
        self.actuated = np.ones(3, dtype=bool)

    def geometry_model(self):
        g = pin.GeometryModel()
        down = pin.utils.rotate("y", np.pi / 2)
        for j in (2, 3):
            place = pin.SE3(down, np.array([0.15, 0, 0]))
            g.addGeometryObject(pin.GeometryObject(f"link{j}", j, 0, place, coal.Capsule(self.radius, 0.3 - 2 * self.radius - 1e-3)))
        return g


@dataclass
class BallRobot(_LinksByNumber):
    """Cartesian x, y, z (prismatic, 1 kg per carriage) carrying a ball of `radius` centred
    on its tool frame link3: a robot whose contact with a flat face has a closed form (the
    ball touches when the tool is `radius` in front of the face, along its normal)."""

    model: pin.Model = None
    q0: np.ndarray = None
    loops: list = field(default_factory=list)
    devices: list = field(default_factory=list)
    actuated: np.ndarray = None
    radius: float = 0.01
    is_tree: bool = True

    def __post_init__(self):
        m = pin.Model()
        j = 0
        for k, axis in enumerate((pin.JointModelPX(), pin.JointModelPY(), pin.JointModelPZ())):
            j = m.addJoint(j, axis, pin.SE3.Identity(), f"j{k + 1}")
            m.appendBodyToJoint(j, pin.Inertia(1.0, np.zeros(3), np.eye(3) * 0.01), pin.SE3.Identity())
            m.addFrame(pin.Frame(f"link{k + 1}", j, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
        m.lowerPositionLimit[:] = -0.5
        m.upperPositionLimit[:] = 0.5
        m.effortLimit[:] = 100.0
        self.model = m
        self.q0 = np.zeros(3)
        self.actuated = np.ones(3, dtype=bool)

    def geometry_model(self):
        g = pin.GeometryModel()
        g.addGeometryObject(pin.GeometryObject("ball", 3, 0, pin.SE3.Identity(), coal.Sphere(self.radius)))
        return g
