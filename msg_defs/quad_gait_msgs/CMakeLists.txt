cmake_minimum_required(VERSION 3.8)
project(quad_gait_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(action_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)
find_package(nav_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/StepCommand.msg"
  "msg/GaitPlan.msg"
  "msg/ContactState.msg"
  "msg/PlantStatus.msg"
  "srv/Plan.srv"
  "action/Walk.action"
  "action/WalkTo.action"
  DEPENDENCIES std_msgs geometry_msgs builtin_interfaces action_msgs sensor_msgs trajectory_msgs nav_msgs
)

# The ROS 2 Jazzy PyPI wheels export their <pkg>__rosidl_generator_py targets
# with the include directories of the machine that built the wheels
# (/opt/python/cp311-cp311/include/python3.11, .../numpy/_core/include).
# CMake refuses to generate with non-existent INTERFACE_INCLUDE_DIRECTORIES, so
# drop those that do not exist here; rosidl_generator_py already adds this
# machine's Python and NumPy include directories to our own targets.
# On a regular ROS 2 install every path exists and this is a no-op.
get_directory_property(_qgm_imported_targets IMPORTED_TARGETS)
foreach(_qgm_target IN LISTS _qgm_imported_targets)
  get_target_property(_qgm_dirs ${_qgm_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _qgm_dirs)
    continue()
  endif()
  set(_qgm_kept "")
  set(_qgm_dropped FALSE)
  foreach(_qgm_dir IN LISTS _qgm_dirs)
    if(_qgm_dir MATCHES "^\\$<" OR EXISTS "${_qgm_dir}")
      list(APPEND _qgm_kept "${_qgm_dir}")
    else()
      set(_qgm_dropped TRUE)
    endif()
  endforeach()
  if(_qgm_dropped)
    message(STATUS "${_qgm_target}: dropping non-existent include directories")
    set_target_properties(${_qgm_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_qgm_kept}")
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
