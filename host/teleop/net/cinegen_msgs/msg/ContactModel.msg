# A robot's estimated contact model at header.stamp (CINEGEN #19, docs/teleop-network.md).
# header.frame_id: "world;ack=N" (frame, then the last operator command the robot applied).
# An empty list is a valid model: no contact (the operator stops rendering one).
std_msgs/Header header
ContactPrimitive[] primitives
