# A ROS 2 package (colcon build), not part of the vorex build: copy or symlink this folder into
# a ROS 2 workspace's src/. It generates vorex_msgs::msg::dds_::Hello_ ..., the types vorexd
# uses on DDS, so a ROS 2 node (rmw_cyclonedds_cpp) talks to vorexd directly (README.md).
cmake_minimum_required(VERSION 3.8)
project(vorex_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  msg/Point2.msg
  msg/LidarSpec.msg
  msg/RobotSpec.msg
  msg/MapGeometry.msg
  msg/Hello.msg
  msg/GoalRequest.msg
  msg/GoalOutcome.msg
  msg/EpisodeReport.msg
  msg/Bye.msg
  msg/Welcome.msg
  msg/Goal.msg
  msg/Error.msg
  msg/ServerBye.msg
  msg/ExplorationMetrics.msg
  msg/OperatorCommand.msg
  msg/CommandAnswer.msg
  msg/FleetEvent.msg
  msg/OdomHello.msg
  msg/OdomGoal.msg
  msg/MapAlignment.msg
  DEPENDENCIES geometry_msgs std_msgs
)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
