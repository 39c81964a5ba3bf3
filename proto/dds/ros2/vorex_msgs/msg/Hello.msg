# vorex.wire.Hello, on /vorex/hello. See proto/dds/vorex_msgs.idl for seq and await_discovery.
string robot_name
uint32 seq
uint32 protocol_version
string fleet_token
RobotSpec spec
geometry_msgs/Pose2D start_pose
uint32 fleet_size
MapGeometry map_hint
uint64 episode_seed
bool await_discovery
