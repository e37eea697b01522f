cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

# The ROS 2 Jazzy PyPI wheels export their <pkg>__rosidl_generator_py targets
# with the include directories of the machine that built the wheels
# (/opt/python/cp311-cp311/include/python3.11, .../numpy/_core/include).
# CMake refuses to generate with non-existent INTERFACE_INCLUDE_DIRECTORIES, so
# drop those that do not exist here; rosidl_generator_py already adds this
# machine's Python and NumPy include directories to our own targets.
# On a regular ROS 2 install every path exists and this is a no-op.
get_directory_property(_tfm_imported_targets IMPORTED_TARGETS)
foreach(_tfm_target IN LISTS _tfm_imported_targets)
  get_target_property(_tfm_dirs ${_tfm_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _tfm_dirs)
    continue()
  endif()
  set(_tfm_kept "")
  set(_tfm_dropped FALSE)
  foreach(_tfm_dir IN LISTS _tfm_dirs)
    if(_tfm_dir MATCHES "^\\$<" OR EXISTS "${_tfm_dir}")
      list(APPEND _tfm_kept "${_tfm_dir}")
    else()
      set(_tfm_dropped TRUE)
    endif()
  endforeach()
  if(_tfm_dropped)
    message(STATUS "${_tfm_target}: dropping non-existent include directories")
    set_target_properties(${_tfm_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_tfm_kept}")
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
