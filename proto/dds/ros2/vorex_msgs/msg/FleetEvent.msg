# vorex.wire.FleetEvent, on /vorex/events (reliable, transient local, keep last 100): one per change.
# kind: 1 ROBOT_JOINED, 2 ROBOT_LEFT, 3 ROBOT_DROPPED, 4 PAUSED, 5 RESUMED, 6 GOAL_GIVEN,
# 7 GOAL_ENDED, 8 EPISODE_STARTED, 9 EPISODE_ENDED, 10 COVERAGE, 11 ROBOT_RETIRED,
# 12 ROBOT_RESTORED, 13 RETURNING_HOME, 14 STOPPED, 15 TARGET_COVERAGE_SET.
uint32 kind
float64 stamp_s                 # [s]
uint64 episode_id
uint32 robot_id
string robot_name
uint32 step
bool has_goal                   # false: goal holds no pose
geometry_msgs/Pose2D goal       # [m], [rad] in "map"
uint32 no_target_reason         # Goal's reasons: 1 DONE ... 7 RETURNED_HOME
uint32 outcome                  # GoalOutcome's status
string end_reason
float64 known_share             # [0, 1]
string detail
