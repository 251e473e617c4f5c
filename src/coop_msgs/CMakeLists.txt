cmake_minimum_required(VERSION 3.16)
project(coop_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/WrenchBank.msg"
  "msg/ArmState.msg"
  "msg/JointCommand.msg"
  "msg/ArmStatus.msg"
  "msg/ControllerStatus.msg"
  "msg/GroundTruth.msg"
  "srv/ResetArm.srv"
  DEPENDENCIES std_msgs geometry_msgs sensor_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()

# The ROS 2 Jazzy wheels from PyPI were built in a manylinux container: their imported targets
# <pkg>::<pkg>__rosidl_generator_py carry that container's Python include path
# (/opt/python/cp311-cp311/...), which does not exist here and fails CMake's generate step.
# Replace those entries by this interpreter's include directories, on every imported target
# (rosidl_generate_interfaces imports further message packages, e.g. service_msgs, itself).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
get_property(_coop_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_tgt IN LISTS _coop_imported)
  get_target_property(_dirs ${_tgt} INTERFACE_INCLUDE_DIRECTORIES)
  if(_dirs AND "${_dirs}" MATCHES "/opt/python/")
    set(_fixed "")
    foreach(_d IN LISTS _dirs)
      if(NOT _d MATCHES "^/opt/python/")
        list(APPEND _fixed "${_d}")
      endif()
    endforeach()
    list(APPEND _fixed ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
    set_target_properties(${_tgt} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_fixed}")
  endif()
endforeach()
