cmake_minimum_required(VERSION 3.16)
project(vs_interfaces NONE)
enable_language(C CXX)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)

# The PyPI wheels export *__rosidl_generator_py targets whose include paths point at the machine that
# built the wheels (/opt/python/...). Point them at this machine's Python and NumPy headers instead.
foreach(_pkg std_msgs geometry_msgs builtin_interfaces)
  foreach(_tgt ${_pkg}::${_pkg}__rosidl_generator_py)
    if(TARGET ${_tgt})
      get_target_property(_inc ${_tgt} INTERFACE_INCLUDE_DIRECTORIES)
      if(_inc MATCHES "/opt/python/")
        set_target_properties(${_tgt} PROPERTIES
          INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
      endif()
    endif()
  endforeach()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/PoseEstimate.msg"
  "msg/ServoStatus.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
