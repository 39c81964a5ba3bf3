# vorex.wire.GoalOutcome, on /vorex/goal_outcome. status: 1 REACHED, 2 UNREACHABLE, 3 BLOCKED,
# 4 TIMED_OUT.
string robot_name
uint32 seq                  # this message's number among the robot's; 0: not numbered
uint32 observations_before  # observations published before it; 0: none awaited
uint32 robot_id
uint32 status
float64 stamp_s  # [s]
