# The progress of a vorex exploration episode for plotting, on /vorex/metrics (the live view
# and the MCAP export).
std_msgs/Header header
uint32 step        # decision rounds so far
float64 coverage   # [0, 1] share of the explorable free area explored
float64 overlap    # [0, 1] share of the explored area seen by more than one robot
