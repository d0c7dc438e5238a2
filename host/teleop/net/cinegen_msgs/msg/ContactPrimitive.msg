# One primitive of a robot's local contact model (model-mediated teleoperation, CINEGEN #19).
# Frame: the ContactModel's header.frame_id (the robot's world frame).
# PLANE: the half-space normal . (x - point) >= 0 is free space; the obstacle is behind.
# SPHERE: a solid ball of `radius` around `point`.
# The renderer pushes back with stiffness * penetration + damping * penetration rate,
# along `normal` (plane) or radially (sphere).
uint8 PLANE=0
uint8 SPHERE=1
uint8 kind
geometry_msgs/Point point
geometry_msgs/Vector3 normal     # unit, out of the obstacle (plane only; zero for a sphere)
float64 radius                   # m (sphere only)
float64 stiffness                # N/m
float64 damping                  # N*s/m
float64 friction                 # Coulomb coefficient, 0: frictionless
