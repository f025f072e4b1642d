cmake_minimum_required(VERSION 3.8)
project(armaware_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(shape_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Grasp.msg"
  "msg/GraspArray.msg"
  "msg/Obstacle.msg"
  "srv/GenerateGrasps.srv"
  "srv/ExecuteGrasp.srv"
  "srv/ResetSimulation.srv"
  DEPENDENCIES std_msgs geometry_msgs sensor_msgs shape_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
