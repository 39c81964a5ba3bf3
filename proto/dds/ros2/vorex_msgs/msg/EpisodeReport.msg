# vorex.wire.EpisodeReport, on /vorex/episode_report. end: the values of
# vorex.wire.EpisodeReport.End.
string robot_name
uint32 seq
uint32 observations_before
uint32 robot_id
uint32 end
uint32 steps
float64 time_s         # [s]
float64 true_coverage  # [0, 1]
float64 overlap        # [0, 1]
float64 path_m         # [m]
