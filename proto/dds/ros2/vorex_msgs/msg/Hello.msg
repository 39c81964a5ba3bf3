# vorex.wire.Hello, on /vorex/hello: starts a session for (robot_name, this DomainParticipant).
# README.md of this package has the session, the topics and their QoS.
string robot_name
uint32 seq  # 1, the first of the robot's numbered messages; 0: not numbered
uint32 protocol_version
string fleet_token
RobotSpec spec
geometry_msgs/Pose2D start_pose
uint32 fleet_size
MapGeometry map_hint
uint64 episode_seed
# true: the robot already has its writers and readers (README.md, "Addressing and order") and
# the server answers once it has discovered them (at most 10 s); false: it answers at once.
bool await_discovery
