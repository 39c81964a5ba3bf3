# vorex.wire.Bye from a robot, on /vorex/bye.
string robot_name
uint32 seq                  # this message's number among the robot's; 0: not numbered
uint32 observations_before  # observations published before it; 0: none awaited
string reason
