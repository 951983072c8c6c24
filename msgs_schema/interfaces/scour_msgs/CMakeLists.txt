cmake_minimum_required(VERSION 3.16)
project(scour_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/AccelBlock.msg"
  "msg/Departure.msg"
  "msg/ModalEstimate.msg"
  "msg/ModalEstimates.msg"
  "msg/ScourAlert.msg"
  "msg/PassTruth.msg"
  "msg/BridgeTruth.msg"
  "msg/AxleCrossing.msg"
  "msg/HostIdentity.msg"
  "msg/Episodes.msg"
  DEPENDENCIES std_msgs builtin_interfaces
)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
