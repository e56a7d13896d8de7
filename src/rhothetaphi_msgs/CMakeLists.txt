cmake_minimum_required(VERSION 3.16)
project(rhothetaphi_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ControllerState.msg"
  "msg/SimulatorStatus.msg"
  DEPENDENCIES std_msgs
)

# PyPI-wheel workaround, a no-op on a regular ROS 2 install (see the module).
include(cmake/fix_wheel_python_includes.cmake)
rhothetaphi_fix_wheel_python_includes()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
