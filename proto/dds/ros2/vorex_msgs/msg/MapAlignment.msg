# vorex.wire.MapAlignment, on /vorex/alignment, to odom robots only: the server's estimate of
# where the robot's "<robot>/odom" frame lies in "map", sent after the Welcome once the server
# has one, and again whenever it changes. When aligned, the same transform is also published
# on /tf (tf2_msgs/TFMessage, parent "map", child "<robot>/odom").
string robot_name
uint8[16] participant_guid
uint32 seq  # this message's number among the server's to this robot (1, 2, ...)
uint32 robot_id
bool aligned                        # false: no (more) estimate; goals come in ODOM until there is one
bool has_map_from_odom              # false: "map_from_odom" holds no pose
# [m], [rad] the transform map -> <robot>/odom: a point p in odom is at
# (x + cos(theta) p.x - sin(theta) p.y, y + sin(theta) p.x + cos(theta) p.y) in "map"
geometry_msgs/Pose2D map_from_odom
float64 score                       # [0, 1] how well the robot's map matched the merged map
float64 agreement                   # [0, 1] share of the cells known in both maps that agree
uint32 revision                     # 1, 2, 3, ...: one more with every change of the estimate
float64 stamp_s                     # [s] the robot's stamp of the observation the estimate is from
string reason                       # for people: why it changed
