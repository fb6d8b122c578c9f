cmake_minimum_required(VERSION 3.16)
project(hoist_estimator)

# One package holds the messages (msg/) and the Python code (hoist_estimator/).
# rosidl_generator_py already calls ament_python_install_package(hoist_estimator) for the
# generated module, and a second call fails on Kilted (ros2/rosidl_python#131/#141,
# ament/ament_cmake#514). So the package's own Python files are installed with install(DIRECTORY)
# into the same hoist_estimator/ folder as the generated msg/ module.

find_package(ament_cmake REQUIRED)
find_package(ament_cmake_python REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

set(msg_files
  "msg/VesselMotion.msg"
  "msg/LoadPin.msg"
  "msg/CraneState.msg"
  "msg/HookLoadEstimate.msg"
  "msg/HookLoadAlarm.msg"
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${msg_files}
  DEPENDENCIES std_msgs builtin_interfaces
)
ament_export_dependencies(rosidl_default_runtime)

option(HOIST_ESTIMATOR_INSTALL_PYTHON "install the package's own Python code next to the generated messages" ON)
if(HOIST_ESTIMATOR_INSTALL_PYTHON)
  # PYTHON_INSTALL_DIR is set by ament_cmake_python (lib/python3.X/site-packages).
  install(DIRECTORY hoist_estimator/
    DESTINATION ${PYTHON_INSTALL_DIR}/${PROJECT_NAME}
    PATTERN "__pycache__" EXCLUDE
    PATTERN "msg" EXCLUDE)
  install(DIRECTORY config launch DESTINATION share/${PROJECT_NAME})
  # Executables for `ros2 run hoist_estimator <name>`.
  install(PROGRAMS scripts/hook_load_estimator scripts/hoist-estimator
    DESTINATION lib/${PROJECT_NAME})
endif()

# The ROS 2 wheels' *__rosidl_generator_pyExport.cmake files name include folders of the machine
# that built them (/opt/python/cp311-cp311/...), which do not exist here, and CMake's generate
# step then fails. Replace every missing include folder of an imported target by this
# interpreter's Python or NumPy include folder. On a normal ROS 2 install all folders exist and
# nothing changes. (Target properties are read at generate time, so this may follow the targets.)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
get_property(_hoist_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_target IN LISTS _hoist_imported)
  get_target_property(_includes ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _includes)
    continue()
  endif()
  set(_fixed "")
  set(_changed FALSE)
  foreach(_dir IN LISTS _includes)
    if(_dir MATCHES "^\\$<" OR EXISTS "${_dir}")
      list(APPEND _fixed "${_dir}")
    elseif(_dir MATCHES "numpy")
      list(APPEND _fixed ${Python3_NumPy_INCLUDE_DIRS})
      set(_changed TRUE)
    elseif(_dir MATCHES "python3")
      list(APPEND _fixed ${Python3_INCLUDE_DIRS})
      set(_changed TRUE)
    else()
      message(WARNING "hoist_estimator: ${_target} names a missing include folder ${_dir}")
      list(APPEND _fixed "${_dir}")
    endif()
  endforeach()
  if(_changed)
    list(REMOVE_DUPLICATES _fixed)
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_fixed}")
    message(STATUS "hoist_estimator: replaced missing Python/NumPy include folders of ${_target}")
  endif()
endforeach()

ament_package()
