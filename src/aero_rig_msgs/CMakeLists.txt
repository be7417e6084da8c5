cmake_minimum_required(VERSION 3.8)
project(aero_rig_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
# Every node, tool and test of the rig is Python (rclpy loads the C type supports only),
# so the C++ generators and type supports are left out: they were half of a clean build
# (about 20 s of 40 here). A C++ node would need them back: delete this line.
list(FILTER AMENT_EXTENSIONS_rosidl_generate_idl_interfaces EXCLUDE REGEX "_cpp:")

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/PostCommand.msg"
  "msg/PostState.msg"
  "msg/CornerState.msg"
  "msg/AeroLoad.msg"
  "msg/RigEvent.msg"
  "msg/RunControl.msg"
  "msg/ChassisState.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
