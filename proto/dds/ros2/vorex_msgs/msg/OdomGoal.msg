# vorex.wire.Goal to an odom robot (one that said OdomHello), on /vorex/odom_goal, instead of
# Goal on /vorex/goal. Its odom_target also goes out as a PoseStamped on /<robot>/goal_pose,
# frame "<robot>/odom".
string robot_name
uint8[16] participant_guid
uint32 seq  # this message's number among the server's to this robot (1, 2, ...)
uint32 robot_id
uint32 step
bool has_target                  # false: nothing left for this robot ("target" holds no pose)
geometry_msgs/Pose2D target      # [m], [rad] in "frame"
Point2[] cell                    # [m] in "frame", counter-clockwise, not closed
# without target, why: 1 DONE, 2 NO_FRONTIER, 3 OUT_OF_TIME, 4 PAUSED, 5 STOPPED,
# 6 OUT_OF_SERVICE, 7 RETURNED_HOME (as in Goal); 0 with a target
uint32 no_target_reason
uint32 cell_kind                 # 0 none, 1 geodesic (not in "cell"), 2 euclidean
# 0 MAP: "target" and "cell" are in "map" (the server has aligned this robot); 1 ODOM: in the
# robot's own "<robot>/odom" (not aligned yet: the goal was chosen on the robot's own map)
uint32 frame
bool has_odom_target             # false: "odom_target" holds no pose
geometry_msgs/Pose2D odom_target # [m], [rad]: the target in "<robot>/odom" (equal to "target" when frame is ODOM)
