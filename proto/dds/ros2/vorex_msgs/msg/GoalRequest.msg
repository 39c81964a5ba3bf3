# vorex.wire.GoalRequest, on /vorex/goal_request.
string robot_name
uint32 seq                  # this message's number among the robot's; 0: not numbered
uint32 observations_before  # observations published before it; 0: none awaited
uint32 robot_id
float64 stamp_s  # [s]
