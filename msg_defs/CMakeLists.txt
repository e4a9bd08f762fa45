cmake_minimum_required(VERSION 3.16)
project(explainable_nav_msgs)

# Three ways to build this package:
#  - colcon on a full ROS 2 Jazzy install: the standard ament_cmake path below, nothing special;
#  - colcon in a venv with the PyPI wheels (requirements-colcon.txt, AMENT_PREFIX_PATH and
#    CMAKE_PREFIX_PATH set to the venv, the venv activated): the same path, no CMake arguments;
#  - `pip install ./msg_defs` (scikit-build-core, see pyproject.toml): the ROS build tools come
#    as wheels into pip's isolated build environment, whose prefix is not on any search path.
if(DEFINED SKBUILD)
  # The ROS wheels install their CMake configs and ament index under the Python prefix of the
  # build environment (pip's isolated overlay or, with --no-build-isolation, the venv).
  # Python_EXECUTABLE is passed by scikit-build-core; derive the prefixes from that interpreter.
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
      "import sys, sysconfig; print(';'.join(dict.fromkeys([sysconfig.get_path('data'), sys.prefix])))"
    OUTPUT_VARIABLE _ros_wheel_prefixes
    OUTPUT_STRIP_TRAILING_WHITESPACE
    COMMAND_ERROR_IS_FATAL ANY)
  # pip's isolated build env puts the build requirements in an overlay dir that is on sys.path
  # (site-packages of the overlay); its data prefix is the parent of lib/pythonX.Y/site-packages.
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
      "import sys, pathlib; print(';'.join(str(pathlib.Path(p).parents[2]) for p in sys.path if p.endswith('site-packages') and (pathlib.Path(p).parents[2] / 'share' / 'ament_index').is_dir()))"
    OUTPUT_VARIABLE _ros_overlay_prefixes
    OUTPUT_STRIP_TRAILING_WHITESPACE
    COMMAND_ERROR_IS_FATAL ANY)
  # The isolated build requirements come first: they are what pyproject.toml pinned.
  list(PREPEND _ros_wheel_prefixes ${_ros_overlay_prefixes})
  list(REMOVE_DUPLICATES _ros_wheel_prefixes)
  list(PREPEND CMAKE_PREFIX_PATH ${_ros_wheel_prefixes})
  string(REPLACE ";" ":" _ament_prefix "${_ros_wheel_prefixes}")
  if(DEFINED ENV{AMENT_PREFIX_PATH} AND NOT "$ENV{AMENT_PREFIX_PATH}" STREQUAL "")
    set(ENV{AMENT_PREFIX_PATH} "${_ament_prefix}:$ENV{AMENT_PREFIX_PATH}")
  else()
    set(ENV{AMENT_PREFIX_PATH} "${_ament_prefix}")
  endif()
  # The generators run as `python3 -m ...` subprocesses; make them use this interpreter.
  set(PYTHON_EXECUTABLE "${Python_EXECUTABLE}")
  message(STATUS "explainable_nav_msgs: ROS wheel prefixes: ${_ros_wheel_prefixes}")
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/QAValue.msg"
  "msg/PolicyStep.msg"
  "msg/Plan.msg"
  "msg/Alternative.msg"
  "msg/SkippedQA.msg"
  "msg/Explanation.msg"
  "msg/PlannerStatus.msg"
  "msg/ChangedElement.msg"
  "msg/PlanChange.msg"
  "msg/QADefinition.msg"
  "msg/Location.msg"
  "msg/Corridor.msg"
  "msg/Context.msg"
  "msg/PreferenceQuery.msg"
  "msg/PreferenceAnswer.msg"
  "msg/PreferQuery.msg"
  "msg/PreferAnswer.msg"
  "msg/LegSpeeds.msg"
  "msg/OptionPoint.msg"
  "msg/QuestionAnswer.msg"
  "srv/Explain.srv"
  "srv/CheckPreference.srv"
  "srv/Prefer.srv"
  "srv/Ask.srv"
  "action/ComputeExplainedPath.action"
  DEPENDENCIES std_msgs geometry_msgs nav_msgs builtin_interfaces action_msgs
)

# Wheel bug: the exported *__rosidl_generator_pyExport.cmake files of the ROS wheels name
# include dirs of the wheels' build machine (e.g. /opt/python/cp311-cp311/include/python3.11),
# and CMake's generate step rejects imported targets with non-existent include dirs. This hits
# every build against the wheels (pip's and colcon's alike), so it runs for every build; on a
# full ROS install every folder exists and nothing is dropped.
# Drop the missing entries from every imported target that this directory can see.
function(_drop_missing_include_dirs)
  get_property(_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
  foreach(_target IN LISTS _targets)
    get_target_property(_type ${_target} TYPE)
    if(_type STREQUAL "INTERFACE_LIBRARY" OR _type MATCHES "LIBRARY$")
      get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
      if(_dirs)
        set(_kept "")
        foreach(_dir IN LISTS _dirs)
          if(_dir MATCHES "^\\$<" OR EXISTS "${_dir}")
            list(APPEND _kept "${_dir}")
          endif()
        endforeach()
        set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
      endif()
    endif()
  endforeach()
endfunction()
_drop_missing_include_dirs()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
