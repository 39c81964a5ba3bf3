# vorex.wire.Hello without a start pose (protocol version 2), on /vorex/odom_hello: an "odom
# robot" that does not know where it starts in "map" says this instead of Hello. It then
# reports its poses in its own "<robot>/odom" frame, gets its goals as OdomGoal and the
# server's estimate of where its odom frame lies in "map" as MapAlignment (and on /tf).
# The fields are Hello's but for start_pose; README.md has the session.
string robot_name
uint32 seq  # 1, the first of the robot's numbered messages; 0: not numbered
uint32 protocol_version  # 2
string fleet_token
RobotSpec spec
uint32 fleet_size
MapGeometry map_hint
uint64 episode_seed
# true: the robot already has its writers and readers (README.md, "Addressing and order"; its
# readers of /vorex/odom_goal and /vorex/alignment instead of /vorex/goal) and the server
# answers once it has discovered them (at most 10 s); false: it answers at once.
bool await_discovery
