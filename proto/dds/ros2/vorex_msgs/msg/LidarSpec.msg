# vorex.wire.LidarSpec: the robot's planar LiDAR, beams evenly spaced over the full circle.
uint32 beams
float64 angle_min           # [rad]
float64 range_min           # [m]
float64 range_max           # [m]
float64 range_noise_stddev  # [m]
