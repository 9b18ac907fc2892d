# tf2_msgs' messages, built with the Jazzy wheels' rosidl and installed into .venv/ beside
# geometry_msgs (see the Makefile, $(TF2_STAMP)).
cmake_minimum_required(VERSION 3.21)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TF2Error.msg"
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

# The wheels of the message packages were built in a manylinux container, and their
# *__rosidl_generator_py targets name its Python headers (/opt/python/cp311-cp311/...), which
# no other machine has: CMake refuses to generate with a missing include directory. Drop
# those; rosidl_generator_py adds this interpreter's and NumPy's headers itself.
get_property(_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_target IN LISTS _imported)
  if(_target MATCHES "__rosidl_generator_py$")
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(_dirs)
      list(FILTER _dirs EXCLUDE REGEX "^/opt/python/")
      set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_dirs}")
    endif()
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
