cmake_minimum_required(VERSION 3.0.2)
project(diff_drive_can)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)
# CI builds with -Werror (.ci/run sets DIFF_DRIVE_CAN_WERROR=ON for scripts/setup): a new
# warning fails the build there. Eigen's headers are system headers (their own warnings are not
# ours); the benchmarks' anchor, someone else's code, is exempt.
option(DIFF_DRIVE_CAN_WERROR "Treat the package's compiler warnings as errors" OFF)
if(DIFF_DRIVE_CAN_WERROR)
  add_compile_options(-Werror)
endif()

# The ROS packages the package builds against; the same list (but message_generation, a build
# tool) is exported as CATKIN_DEPENDS and named in package.xml.
set(ROS_DEPS roscpp std_msgs std_srvs geometry_msgs nav_msgs sensor_msgs tf2 tf2_ros tf2_msgs
             urdf diagnostic_updater diagnostic_msgs rosbag dynamic_reconfigure)
find_package(catkin REQUIRED COMPONENTS ${ROS_DEPS} message_generation)
find_package(Eigen3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(YAML_CPP REQUIRED yaml-cpp)
find_package(urdfdom REQUIRED)

add_message_files(FILES ControllerState.msg WheelState.msg WheelStates.msg WheelVoltages.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
# base_controller's live parameters (doc/parameters.md): BaseControllerConfig.h and the python
# module that dynparam and rqt_reconfigure read; before catkin_package.
generate_dynamic_reconfigure_options(cfg/BaseController.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES diff_drive_can_core diff_drive_can_config diff_drive_can_socketcan diff_drive_can_ros
  CATKIN_DEPENDS ${ROS_DEPS} message_runtime
  DEPENDS EIGEN3 YAML_CPP urdfdom)

include_directories(include)
include_directories(SYSTEM ${EIGEN3_INCLUDE_DIR})

# Layer 1: the ROS-free core (kinematics, dynamics, wheel model, odometry, the base's control
# loop, controller, feedback plausibility, identification, simulator, CAN protocol). Eigen only.
add_library(diff_drive_can_core
  src/core/control/base_control_loop.cpp
  src/core/control/disturbance_observer.cpp
  src/core/control/loop_input.cpp
  src/core/control/period_scheduler.cpp
  src/core/control/speed_limiter.cpp
  src/core/control/square_driver.cpp
  src/core/control/umbmark_sequence.cpp
  src/core/control/wheel_speed_controller.cpp
  src/core/control/wheel_speed_estimator.cpp
  src/core/identification/bus_record.cpp
  src/core/identification/excitation.cpp
  src/core/identification/excitation_guard.cpp
  src/core/identification/identification.cpp
  src/core/identification/online_identification.cpp
  src/core/identification/recursive_least_squares.cpp
  src/core/identification/savitzky_golay.cpp
  src/core/model/dc_motor.cpp
  src/core/model/diff_drive_kinematics.cpp
  src/core/model/efforts.cpp
  src/core/model/planar_rotation.cpp
  src/core/model/robot_constraints.cpp
  src/core/model/robot_dynamics.cpp
  src/core/model/robot_parameters.cpp
  src/core/model/state_equation.cpp
  src/core/model/wheel_constraints.cpp
  src/core/odometry/odometry.cpp
  src/core/odometry/odometry_report.cpp
  src/core/odometry/umbmark.cpp
  src/core/odometry/wheel_angle_feed.cpp
  src/core/odometry/wheel_states_pairing.cpp
  src/core/parameter_check.cpp
  src/core/protocol/can_frame_text.cpp
  src/core/protocol/can_protocol.cpp
  src/core/protocol/feedback_plausibility.cpp
  src/core/simulation/closed_loop_simulation.cpp
  src/core/simulation/feedback_transmitter.cpp
  src/core/simulation/model_clock.cpp
  src/core/simulation/motor_sim_timeline.cpp
  src/core/simulation/simulated_base.cpp
  src/core/simulation/simulated_motor_controller.cpp)

# Layer 1b: the core's file loaders, config/*.yaml (yaml-cpp) and URDF (urdfdom), kept out of
# the core so that it links Eigen only.
add_library(diff_drive_can_config
  src/config/robot_parameters_yaml.cpp
  src/config/urdf_geometry.cpp)
target_include_directories(diff_drive_can_config PRIVATE ${YAML_CPP_INCLUDE_DIRS}
                           ${urdfdom_INCLUDE_DIRS})
target_link_libraries(diff_drive_can_config diff_drive_can_core ${YAML_CPP_LIBRARIES}
                      ${urdfdom_LIBRARIES})

# Layer 2: SocketCAN and the motor-controller driver (Linux, no ROS).
add_library(diff_drive_can_socketcan
  src/can/motor_driver.cpp
  src/can/socketcan.cpp)
target_link_libraries(diff_drive_can_socketcan diff_drive_can_core)

# Layer 3: ROS glue shared by the nodes (parameters, URDF from robot_description, messages,
# the live parameters of cfg/BaseController.cfg).
add_library(diff_drive_can_ros
  src/ros/base_controller_diagnostics.cpp
  src/ros/drive_geometry_config.cpp
  src/ros/excite_config.cpp
  src/ros/loop_reconfigure.cpp
  src/ros/node_config.cpp
  src/ros/wheel_feedback_input.cpp
  src/ros/wheel_state_conversion.cpp)
target_include_directories(diff_drive_can_ros PUBLIC ${catkin_INCLUDE_DIRS})
add_dependencies(diff_drive_can_ros ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
target_link_libraries(diff_drive_can_ros diff_drive_can_socketcan diff_drive_can_config
                      diff_drive_can_core ${catkin_LIBRARIES})

# Nodes: src/nodes/<name>_node.cpp → <name>.
set(NODES base_controller bus_recorder calibrate_odometry can_driver excite identify_online motor_sim
          odometry)
foreach(name ${NODES})
  add_executable(${name} src/nodes/${name}_node.cpp)
  add_dependencies(${name} ${PROJECT_NAME}_generate_messages_cpp)
  target_link_libraries(${name} diff_drive_can_ros)
endforeach()
add_dependencies(base_controller ${PROJECT_NAME}_gencfg)

# Tools: src/tools/<name>.cpp → <name> (ROS-free); src/tools/ros/identify.cpp reads a recorded
# run with the rosbag API, the math is the core's (identification.h).
set(TOOLS identification_benchmark model_demo wheel_model)
foreach(name ${TOOLS})
  add_executable(${name} src/tools/${name}.cpp)
  target_link_libraries(${name} diff_drive_can_socketcan diff_drive_can_config)
endforeach()
target_include_directories(wheel_model PRIVATE ${YAML_CPP_INCLUDE_DIRS})
target_link_libraries(wheel_model ${YAML_CPP_LIBRARIES})
add_executable(identify src/tools/ros/identify.cpp)
add_dependencies(identify ${PROJECT_NAME}_generate_messages_cpp)
target_link_libraries(identify diff_drive_can_ros)

install(TARGETS diff_drive_can_core diff_drive_can_config diff_drive_can_socketcan
                diff_drive_can_ros
        ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS ${NODES} ${TOOLS} identify
        RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY cfg config doc launch urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# The msg files are installed by add_message_files (share/diff_drive_can/msg).
catkin_install_python(PROGRAMS
  scripts/decode_candump.py
  scripts/drive_path.py
  scripts/plot_identification.py
  scripts/plot_run.py
  scripts/summarize_results.py
  scripts/teleop_keyboard.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # Unit tests of the core, its loaders and the CAN layer: test/unit/<name>.cpp → gtest <name>.
  foreach(name
      base_control_loop_test base_controller_diagnostics_test base_controller_settings_test
      bus_record_test can_dbc_test can_protocol_test closed_loop_simulation_test
      disturbance_observer_test dynamics_test efforts_test excitation_guard_test
      feedback_plausibility_test identification_test kinematics_test link_outages_test
      loop_input_test model_clock_test motor_driver_test motor_sim_timeline_test
      odometry_report_test odometry_test online_identification_test parameter_check_test
      period_scheduler_test robot_constraints_test
      robot_parameters_test shipped_configuration_test
      parameter_double_buffer_test simulated_base_test simulated_motor_controller_test
      socketcan_test speed_limiter_test
      state_equation_test umbmark_test urdf_geometry_test urdf_inertials_test
      wheel_constraints_test
      wheel_feedback_input_test
      wheel_speed_controller_test wheel_speed_estimator_test wheel_state_conversion_test
      wheel_states_pairing_test)
    catkin_add_gtest(${name} test/unit/${name}.cpp)
    target_link_libraries(${name} diff_drive_can_socketcan diff_drive_can_config
                          diff_drive_can_core gtest_main)
    target_compile_definitions(${name} PRIVATE PACKAGE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  endforeach()
  # The shipped config/base_controller.yaml and can.yaml are read with yaml-cpp directly.
  target_include_directories(shipped_configuration_test PRIVATE ${YAML_CPP_INCLUDE_DIRS})
  target_link_libraries(shipped_configuration_test ${YAML_CPP_LIBRARIES})
  # The URDF's inertials are read with urdfdom directly (the loader reads only the geometry).
  target_include_directories(urdf_inertials_test PRIVATE ${urdfdom_INCLUDE_DIRS})
  target_link_libraries(urdf_inertials_test ${urdfdom_LIBRARIES})
  # The ROS glue's message building (no master): the library and the generated messages.
  add_dependencies(wheel_state_conversion_test ${PROJECT_NAME}_generate_messages_cpp)
  target_link_libraries(wheel_state_conversion_test diff_drive_can_ros)
  # base_controller's diagnostics, settings checks and both nodes' feedback input: the ROS
  # glue without a master.
  foreach(name base_controller_diagnostics_test base_controller_settings_test
               wheel_feedback_input_test)
    add_dependencies(${name} ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
    target_link_libraries(${name} diff_drive_can_ros)
  endforeach()
  # The live parameters' names and conversions against the generated BaseControllerConfig.
  # Identification from bus times, end to end on vcan0 (roslaunch identify.launch inside it).
  catkin_add_gtest(identify_bus_times_test test/unit/identify_bus_times_test.cpp)
  target_link_libraries(identify_bus_times_test diff_drive_can_config diff_drive_can_core
                        gtest_main)
  target_compile_definitions(identify_bus_times_test PRIVATE
                             PACKAGE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(identify_bus_times_test identify bus_recorder can_driver excite motor_sim)
  catkin_add_gtest(loop_reconfigure_test test/unit/loop_reconfigure_test.cpp)
  add_dependencies(loop_reconfigure_test ${PROJECT_NAME}_gencfg)
  target_link_libraries(loop_reconfigure_test diff_drive_can_ros gtest_main)
  # Rostests on vcan: test/rostest/<name>.test, with gtest nodes test/rostest/<name>_node.cpp.
  find_package(rostest REQUIRED)
  foreach(name can_bus drive fault identify_online node_config timeout_disabled two_robots)
    catkin_add_executable_with_gtest(${name}_node test/rostest/${name}_node.cpp EXCLUDE_FROM_ALL)
    add_dependencies(${name}_node ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
    target_link_libraries(${name}_node diff_drive_can_ros)
    add_dependencies(tests ${name}_node)
  endforeach()
  # node_config reads the package URDF and a broken one from the source tree.
  target_compile_definitions(node_config_node PRIVATE PACKAGE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  foreach(name
      can_bus candump_dbc drive_acceleration_limit drive_cmd_vel_timeout drive_constant_twist
      drive_nan_command drive_odometry_tf drive_reconfigure drive_reset_odometry drive_square
      drive_wheel_setpoints fault_bus_off fault_controller_restart fault_foreign_commands
      fault_forged_tick_jump fault_interface_down fault_malformed_feedback fault_random_frames
      fault_replayed_feedback fault_silent_controller fault_silent_transmitter fault_unrelated_flood
      identify_online_drifted identify_online_matches node_config
      startup_bad_realtime_priority startup_bad_urdf startup_negative_radius timeout_disabled two_robots)
    add_rostest(test/rostest/${name}.test)
  endforeach()
endif()

# Benchmarks (bench/; scripts/bench runs them and writes doc/BENCHMARKS.md). With
# BENCH_ANCHOR_SRC (a ros_controllers checkout) its diff_drive_controller odometry.cpp/.h are
# compiled unmodified as the anchor the report compares against; without it the benchmarks
# build without the anchor and the report says "anchor unavailable". Google Benchmark is
# libbenchmark-dev (scripts/setup installs it); where it is missing they are not built.
find_package(benchmark QUIET)
set(BENCH_ANCHOR_SRC "" CACHE PATH "ros_controllers checkout for the benchmarks' anchor (empty: none)")
set(BENCH_BUILD "${CMAKE_BUILD_TYPE}, ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, flags:${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_RELEASE}")
set(BENCH_DEFINITIONS BENCH_BUILD="${BENCH_BUILD}")
set(BENCH_ANCHOR_ODOMETRY ${BENCH_ANCHOR_SRC}/diff_drive_controller/src/odometry.cpp)
unset(BENCH_ANCHOR_LIBRARY)
if(NOT benchmark_FOUND)
  message(WARNING "benchmarks: Google Benchmark (libbenchmark-dev) not found: bench/ not built")
elseif(BENCH_ANCHOR_SRC AND EXISTS ${BENCH_ANCHOR_ODOMETRY})
  find_package(Boost REQUIRED)  # accumulators, header-only
  # The anchor's own commit: only when BENCH_ANCHOR_SRC is the top of a git checkout (inside
  # another repository, rev-parse would name that one's commit).
  execute_process(COMMAND git -C ${BENCH_ANCHOR_SRC} rev-parse --show-toplevel HEAD
                  OUTPUT_VARIABLE BENCH_ANCHOR_GIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  string(REPLACE "\n" ";" BENCH_ANCHOR_GIT "${BENCH_ANCHOR_GIT}")
  list(LENGTH BENCH_ANCHOR_GIT BENCH_ANCHOR_GIT_N)
  set(BENCH_ANCHOR_COMMIT "")
  get_filename_component(BENCH_ANCHOR_REAL ${BENCH_ANCHOR_SRC} REALPATH)
  if(BENCH_ANCHOR_GIT_N EQUAL 2)
    list(GET BENCH_ANCHOR_GIT 0 BENCH_ANCHOR_TOP)
    if(BENCH_ANCHOR_TOP STREQUAL BENCH_ANCHOR_REAL)
      list(GET BENCH_ANCHOR_GIT 1 BENCH_ANCHOR_COMMIT)
    endif()
  endif()
  if(NOT BENCH_ANCHOR_COMMIT)
    set(BENCH_ANCHOR_COMMIT "unknown commit")
  endif()
  add_library(bench_anchor_ddc_odometry STATIC ${BENCH_ANCHOR_ODOMETRY})
  target_compile_options(bench_anchor_ddc_odometry PRIVATE -Wno-error)
  target_include_directories(bench_anchor_ddc_odometry SYSTEM PUBLIC
                             ${BENCH_ANCHOR_SRC}/diff_drive_controller/include ${Boost_INCLUDE_DIRS})
  target_compile_options(bench_anchor_ddc_odometry PRIVATE -w)  # its code, its warnings
  target_link_libraries(bench_anchor_ddc_odometry ${catkin_LIBRARIES})  # ros::Time (rostime)
  set(BENCH_ANCHOR_LIBRARY bench_anchor_ddc_odometry)
  list(APPEND BENCH_DEFINITIONS BENCH_HAVE_ANCHOR
       BENCH_ANCHOR_COMMIT="ros_controllers ${BENCH_ANCHOR_COMMIT}")
  message(STATUS "benchmarks: anchor from ${BENCH_ANCHOR_SRC} (${BENCH_ANCHOR_COMMIT})")
elseif(BENCH_ANCHOR_SRC)
  message(WARNING "benchmarks: no ${BENCH_ANCHOR_ODOMETRY}: built without the anchor")
endif()
if(benchmark_FOUND)
  add_library(diff_drive_can_bench_streams STATIC bench/wheel_streams.cpp)
  target_link_libraries(diff_drive_can_bench_streams diff_drive_can_core)
  add_executable(bench_core bench/core_benchmark.cpp)
  target_link_libraries(bench_core benchmark::benchmark)
  add_executable(bench_odometry_accuracy bench/odometry_accuracy.cpp)
  add_executable(bench_twist_lag bench/twist_lag.cpp)
  add_executable(bench_tracking bench/tracking.cpp)
  foreach(name bench_core bench_odometry_accuracy bench_twist_lag bench_tracking)
    target_compile_definitions(${name} PRIVATE ${BENCH_DEFINITIONS})
    target_link_libraries(${name} diff_drive_can_bench_streams ${BENCH_ANCHOR_LIBRARY} diff_drive_can_core)
    install(TARGETS ${name} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  endforeach()
  target_link_libraries(bench_tracking diff_drive_can_config)  # --robot robot.yaml
endif()
# The running stack's timing, measured from the bus (bench/guest_timing.py runs it in the
# vcan guest); roscpp and SocketCAN only, no Google Benchmark.
add_executable(bench_bus_timing bench/bus_timing.cpp)
target_link_libraries(bench_bus_timing diff_drive_can_socketcan ${catkin_LIBRARIES})
install(TARGETS bench_bus_timing RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
