# vorex.wire.RobotSpec
float64 radius             # [m]
float64 max_linear_speed   # [m/s]
float64 max_linear_accel   # [m/s^2]
float64 max_angular_speed  # [rad/s]
float64 max_angular_accel  # [rad/s^2]
LidarSpec lidar
