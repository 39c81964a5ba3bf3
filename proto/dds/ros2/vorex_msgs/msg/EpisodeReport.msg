# vorex.wire.EpisodeReport, on /vorex/episode_report, from simulators only (they know the
# ground truth). end: 1 COVERAGE, 2 STEP_CAP, 3 TIME_CAP, 4 NO_FRONTIER, 5 STALLED.
string robot_name
uint32 seq                  # this message's number among the robot's; 0: not numbered
uint32 observations_before  # observations published before it; 0: none awaited
uint32 robot_id
uint32 end
uint32 steps
float64 time_s         # [s]
float64 true_coverage  # [0, 1]
float64 overlap        # [0, 1]
float64 path_m         # [m]
