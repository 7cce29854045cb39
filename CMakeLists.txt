cmake_minimum_required(VERSION 3.0.2)
project(diff_drive_can)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

set(ROS_DEPS roscpp std_msgs std_srvs geometry_msgs nav_msgs sensor_msgs tf2 tf2_ros tf2_msgs
             urdf diagnostic_updater diagnostic_msgs message_generation rosbag)
find_package(catkin REQUIRED COMPONENTS ${ROS_DEPS})
find_package(Eigen3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(YAML_CPP REQUIRED yaml-cpp)
find_package(urdfdom REQUIRED)

file(GLOB MSG_FILES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/msg ${CMAKE_CURRENT_SOURCE_DIR}/msg/*.msg)
add_message_files(FILES ${MSG_FILES})
file(GLOB SRV_FILES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/srv ${CMAKE_CURRENT_SOURCE_DIR}/srv/*.srv)
if(SRV_FILES)
  add_service_files(FILES ${SRV_FILES})
endif()
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES diff_drive_can_core diff_drive_can_socketcan
  CATKIN_DEPENDS roscpp std_msgs geometry_msgs nav_msgs sensor_msgs tf2_ros message_runtime
  DEPENDS EIGEN3)

include_directories(include ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR} ${YAML_CPP_INCLUDE_DIRS}
                    ${urdfdom_INCLUDE_DIRS})

# Layer 1: the ROS-free core (kinematics, dynamics, wheel model, odometry, controller, CAN protocol).
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS src/core/*.cpp)
add_library(diff_drive_can_core ${CORE_SOURCES})
target_link_libraries(diff_drive_can_core ${YAML_CPP_LIBRARIES} ${urdfdom_LIBRARIES})

# Layer 2: SocketCAN and the motor-controller driver (Linux, no ROS).
file(GLOB CAN_SOURCES CONFIGURE_DEPENDS src/can/*.cpp)
add_library(diff_drive_can_socketcan ${CAN_SOURCES})
target_link_libraries(diff_drive_can_socketcan diff_drive_can_core)

# Layer 3: ROS glue shared by the nodes (parameters, message conversion).
file(GLOB ROS_SOURCES CONFIGURE_DEPENDS src/ros/*.cpp)
if(ROS_SOURCES)
  add_library(diff_drive_can_ros ${ROS_SOURCES})
  add_dependencies(diff_drive_can_ros ${PROJECT_NAME}_generate_messages_cpp)
  target_link_libraries(diff_drive_can_ros diff_drive_can_socketcan diff_drive_can_core ${catkin_LIBRARIES})
  set(ROS_GLUE diff_drive_can_ros)
endif()

# Nodes (src/nodes/<name>_node.cpp → <name>) and tools (src/tools/<name>.cpp → <name>).
file(GLOB NODE_SOURCES CONFIGURE_DEPENDS src/nodes/*_node.cpp)
foreach(src ${NODE_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "_node$" "" name ${name})
  add_executable(${name} ${src})
  add_dependencies(${name} ${PROJECT_NAME}_generate_messages_cpp)
  target_link_libraries(${name} ${ROS_GLUE} diff_drive_can_socketcan diff_drive_can_core ${catkin_LIBRARIES})
  install(TARGETS ${name} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()
file(GLOB TOOL_SOURCES CONFIGURE_DEPENDS src/tools/*.cpp)
foreach(src ${TOOL_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} diff_drive_can_socketcan diff_drive_can_core)
  install(TARGETS ${name} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

# identify: reads a recorded run with the rosbag API; the math is the core's (identification.h).
add_executable(identify src/tools/ros/identify.cpp)
add_dependencies(identify ${PROJECT_NAME}_generate_messages_cpp)
target_link_libraries(identify diff_drive_can_core ${catkin_LIBRARIES})
install(TARGETS identify RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(TARGETS diff_drive_can_core diff_drive_can_socketcan
        ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch urdf config doc DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
file(GLOB SCRIPTS scripts/*.py)
catkin_install_python(PROGRAMS ${SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # Unit tests of the core and the CAN layer: test/unit/<name>_test.cpp → gtest <name>_test.
  file(GLOB UNIT_TESTS CONFIGURE_DEPENDS test/unit/*_test.cpp)
  foreach(src ${UNIT_TESTS})
    get_filename_component(name ${src} NAME_WE)
    catkin_add_gtest(${name} ${src})
    target_link_libraries(${name} diff_drive_can_socketcan diff_drive_can_core gtest_main)
    target_compile_definitions(${name} PRIVATE PACKAGE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  endforeach()
  # Rostests on vcan: test/rostest/<name>.test, with gtest nodes test/rostest/<name>_node.cpp.
  find_package(rostest REQUIRED)
  file(GLOB ROSTEST_NODES CONFIGURE_DEPENDS test/rostest/*_node.cpp)
  foreach(src ${ROSTEST_NODES})
    get_filename_component(name ${src} NAME_WE)
    catkin_add_executable_with_gtest(${name} ${src} EXCLUDE_FROM_ALL)
    add_dependencies(${name} ${PROJECT_NAME}_generate_messages_cpp)
    target_link_libraries(${name} ${ROS_GLUE} diff_drive_can_socketcan diff_drive_can_core ${catkin_LIBRARIES})
    add_dependencies(tests ${name})
  endforeach()
  file(GLOB ROSTESTS CONFIGURE_DEPENDS test/rostest/*.test)
  foreach(t ${ROSTESTS})
    add_rostest(${t})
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
  execute_process(COMMAND git -C ${BENCH_ANCHOR_SRC} rev-parse HEAD OUTPUT_VARIABLE BENCH_ANCHOR_COMMIT
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT BENCH_ANCHOR_COMMIT)
    set(BENCH_ANCHOR_COMMIT "unknown commit")
  endif()
  add_library(bench_anchor_ddc_odometry STATIC ${BENCH_ANCHOR_ODOMETRY})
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
  foreach(name bench_core bench_odometry_accuracy bench_twist_lag)
    target_compile_definitions(${name} PRIVATE ${BENCH_DEFINITIONS})
    target_link_libraries(${name} diff_drive_can_bench_streams ${BENCH_ANCHOR_LIBRARY} diff_drive_can_core)
    install(TARGETS ${name} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  endforeach()
endif()
