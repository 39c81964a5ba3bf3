# vorex.wire.GoalRequest, on /vorex/goal_request.
string robot_name
uint32 seq
uint32 observations_before
uint32 robot_id
float64 stamp_s  # [s]
