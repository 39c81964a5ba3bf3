# vorex.wire.GoalOutcome, on /vorex/goal_outcome. status: 1 REACHED, 2 UNREACHABLE, 3 BLOCKED,
# 4 TIMED_OUT.
string robot_name
uint32 seq
uint32 observations_before
uint32 robot_id
uint32 status
float64 stamp_s  # [s]
