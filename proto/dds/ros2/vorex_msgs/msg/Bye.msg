# vorex.wire.Bye from a robot, on /vorex/bye.
string robot_name
uint32 seq
uint32 observations_before
string reason
