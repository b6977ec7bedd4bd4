cmake_minimum_required(VERSION 3.16)
project(omni_topo_slam)

# ---------------------------------------------------------------------------------------------
# Build settings
# ---------------------------------------------------------------------------------------------
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
# RelWithDebInfo defaults to -O2; the pipeline's hot loops want -O3 with asserts off.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O3 -g -DNDEBUG")
add_compile_options(-Wall -Wextra)
option(OMNI_TOPO_WERROR "Treat warnings as errors (CI)" OFF)
option(OMNI_TOPO_SANITIZE "Build the core and its tests with ASan + UBSan" OFF)
option(OMNI_TOPO_CORE_ONLY "Plain CMake without catkin: only the core and its unit tests" OFF)
option(OMNI_TOPO_FUZZ "With OMNI_TOPO_CORE_ONLY and clang: the libFuzzer targets of fuzz/" OFF)
if(OMNI_TOPO_WERROR)
  add_compile_options(-Werror)
endif()

# The core's dependencies. FLANN comes as OpenCV's bundled cv::flann (seedable, unlike Debian's
# libflann 1.9.2).
# cv::SIFT is in features2d from OpenCV 4.4 on (before, it was in the non-free contrib modules).
set(OMNI_TOPO_OPENCV_MODULES core imgproc imgcodecs features2d flann)
find_package(OpenCV 4.4 QUIET COMPONENTS ${OMNI_TOPO_OPENCV_MODULES})
if(NOT OpenCV_FOUND)
  find_package(OpenCV QUIET)
  if(OpenCV_FOUND)
    set(_found "OpenCV ${OpenCV_VERSION} in ${OpenCV_DIR}")
  else()
    set(_found "no OpenCV")
  endif()
  message(FATAL_ERROR "omni_topo_slam needs OpenCV >= 4.4 with the modules "
          "${OMNI_TOPO_OPENCV_MODULES} (cv::SIFT is in features2d from 4.4 on), but found ${_found}. "
          "On Debian 12: apt-get install libopencv-dev (scripts/setup does); elsewhere set OpenCV_DIR "
          "to the folder of an OpenCVConfig.cmake of 4.4 or later.")
endif()
find_package(Eigen3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED sqlite3)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)

# The sanitizer and fuzz builds (scripts/sanitize, scripts/fuzz) stop here: the ROS-free
# libraries and their tests only.
if(OMNI_TOPO_CORE_ONLY)
  include(cmake/core_only.cmake)
  return()
endif()

# The catkin packages the ROS layer, the nodelet and the tools build against; the same list is
# exported below (CATKIN_DEPENDS) and declared in package.xml.
set(OMNI_TOPO_CATKIN_DEPENDS
  roscpp rosbag nodelet pluginlib image_transport cv_bridge sensor_msgs geometry_msgs nav_msgs
  std_msgs std_srvs visualization_msgs diagnostic_msgs diagnostic_updater tf2 tf2_ros tf2_msgs
  dynamic_reconfigure)
find_package(catkin REQUIRED COMPONENTS ${OMNI_TOPO_CATKIN_DEPENDS} message_generation)
# The tools' command lines (Boost.Program_options, also a dependency of rosbag).
find_package(Boost REQUIRED COMPONENTS program_options)

add_message_files(DIRECTORY msg FILES Place.msg PlaceEdge.msg TopologicalMap.msg PlaceEvent.msg
                  RankedPlace.msg RouteStep.msg)
add_service_files(DIRECTORY srv FILES GetCurrentPlace.srv QueryPlace.srv GetMap.srv SaveMap.srv
                  LoadMap.srv MergeMap.srv SetLabel.srv GetPlaceImage.srv GetRoute.srv SetMode.srv)
generate_messages(DEPENDENCIES std_msgs sensor_msgs geometry_msgs)
# The parameters dynamic_reconfigure changes while the node runs (omni_topo_slam/TopoSlamConfig.h).
generate_dynamic_reconfigure_options(cfg/TopoSlam.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES omni_topo_slam_core omni_topo_slam_eval omni_topo_slam_synth omni_topo_slam_ros
  CATKIN_DEPENDS ${OMNI_TOPO_CATKIN_DEPENDS} message_runtime)

# ---------------------------------------------------------------------------------------------
# The ROS-free libraries: std, OpenCV (with its FLANN), Eigen, SQLite, yaml-cpp, nlohmann-json. No
# catkin. omni_topo_slam_core (src/core/, what the node runs), omni_topo_slam_eval (src/eval/) and
# omni_topo_slam_synth (src/synth/), defined in cmake/libraries.cmake.
# ---------------------------------------------------------------------------------------------
include(cmake/libraries.cmake)

# ---------------------------------------------------------------------------------------------
# The ROS layer: conversions, parameter loading, the node/nodelet class.
# ---------------------------------------------------------------------------------------------
file(GLOB ROS_SOURCES CONFIGURE_DEPENDS src/ros/*.cpp)
add_library(omni_topo_slam_ros ${ROS_SOURCES})
target_include_directories(omni_topo_slam_ros PUBLIC include ${catkin_INCLUDE_DIRS})
target_link_libraries(omni_topo_slam_ros PUBLIC omni_topo_slam_core ${catkin_LIBRARIES})
add_dependencies(omni_topo_slam_ros ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)

add_executable(topo_slam_node src/nodes/topo_slam_node.cpp)
target_link_libraries(topo_slam_node omni_topo_slam_ros)

add_library(omni_topo_slam_nodelet src/nodelets/topo_slam_nodelet.cpp)
target_link_libraries(omni_topo_slam_nodelet omni_topo_slam_ros)

# Tools: ROS-free pipeline, rosbag only for reading/writing bags (no master needed), and
# query_place, a service client. One command line for all (src/tools/command_line.cpp).
add_library(omni_topo_slam_tools STATIC src/tools/command_line.cpp)
target_include_directories(omni_topo_slam_tools PUBLIC include ${Boost_INCLUDE_DIRS})
target_link_libraries(omni_topo_slam_tools PUBLIC Boost::program_options)
# Each tool links what it calls: topo_slam_offline and query_place the ROS layer (conversions,
# markers), topo_slam_offline also the worlds (--synthetic); make_synthetic_bag and evaluate_map
# only rosbag and the messages besides the ROS-free libraries.
add_executable(topo_slam_offline src/tools/topo_slam_offline.cpp)
target_link_libraries(topo_slam_offline omni_topo_slam_ros omni_topo_slam_synth omni_topo_slam_tools)
add_executable(query_place src/tools/query_place.cpp)
target_link_libraries(query_place omni_topo_slam_ros omni_topo_slam_tools)
add_executable(make_synthetic_bag src/tools/make_synthetic_bag.cpp)
target_include_directories(make_synthetic_bag PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(make_synthetic_bag omni_topo_slam_synth omni_topo_slam_eval omni_topo_slam_tools
                      ${catkin_LIBRARIES})
add_executable(evaluate_map src/tools/evaluate_map.cpp)
target_include_directories(evaluate_map PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(evaluate_map omni_topo_slam_eval omni_topo_slam_tools ${catkin_LIBRARIES})

# merge_maps: ROS-free, map databases only.
add_executable(merge_maps src/tools/merge_maps.cpp)
target_link_libraries(merge_maps omni_topo_slam_core omni_topo_slam_tools)

# The parameter-selection harness: generated worlds in memory, no ROS at all.
add_executable(tune_defaults src/tools/tune_defaults.cpp)
target_link_libraries(tune_defaults omni_topo_slam_synth omni_topo_slam_eval omni_topo_slam_core)

install(TARGETS omni_topo_slam_core omni_topo_slam_eval omni_topo_slam_synth omni_topo_slam_ros
                omni_topo_slam_nodelet topo_slam_node topo_slam_offline make_synthetic_bag evaluate_map
                query_place merge_maps tune_defaults
        ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
        RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/ DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION})
install(DIRECTORY launch config rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---------------------------------------------------------------------------------------------
# Tests: one gtest binary per file in test/core/ (ROS-free), rostests in test/ros/.
# ---------------------------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  file(GLOB CORE_TESTS CONFIGURE_DEPENDS test/core/test_*.cpp)
  foreach(test_src ${CORE_TESTS})
    get_filename_component(test_name ${test_src} NAME_WE)
    catkin_add_gtest(${test_name} ${test_src})
    omni_topo_libraries_of(${test_name} test_libraries)
    target_link_libraries(${test_name} ${test_libraries} gtest_main)
    target_compile_definitions(${test_name} PRIVATE
      OMNI_TOPO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()

  find_package(rostest REQUIRED)
  file(GLOB ROS_TEST_NODES CONFIGURE_DEPENDS test/ros/*_test_node.cpp)
  foreach(node_src ${ROS_TEST_NODES})
    get_filename_component(node_name ${node_src} NAME_WE)
    add_executable(${node_name} EXCLUDE_FROM_ALL ${node_src})
    target_link_libraries(${node_name} omni_topo_slam_ros ${GTEST_LIBRARIES})
    add_dependencies(tests ${node_name})
  endforeach()
  file(GLOB ROS_TESTS CONFIGURE_DEPENDS test/ros/*.test)
  foreach(t ${ROS_TESTS})
    add_rostest(${t} DEPENDENCIES topo_slam_node omni_topo_slam_nodelet topo_slam_offline make_synthetic_bag
                                  evaluate_map query_place merge_maps)
  endforeach()

  # Every launch file: its packages, node types, included files and arguments. The `bag`
  # argument of bag.launch and demo.launch has no default on purpose: bag.launch is checked
  # without it (IGNORE_UNSET_ARGS), demo.launch through test/launch/demo_check.launch, which sets
  # it (demo.launch hands it to an include, which the check cannot resolve unset).
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch/topo_slam.launch DEPENDENCIES topo_slam_node)
  roslaunch_add_file_check(launch/rviz.launch)
  roslaunch_add_file_check(launch/bag.launch IGNORE_UNSET_ARGS DEPENDENCIES topo_slam_node)
  roslaunch_add_file_check(test/launch/demo_check.launch DEPENDENCIES topo_slam_node)
  # A new launch file must get its check above.
  file(GLOB LAUNCH_FILES CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/launch launch/*.launch)
  foreach(launch_file ${LAUNCH_FILES})
    if(NOT launch_file MATCHES "^(topo_slam|rviz|bag|demo)\\.launch$")
      message(FATAL_ERROR "launch/${launch_file} has no roslaunch_add_file_check in CMakeLists.txt")
    endif()
  endforeach()
endif()

# ---------------------------------------------------------------------------------------------
# Benchmarks (Google Benchmark): built, never run by the tests. scripts/bench runs them.
# ---------------------------------------------------------------------------------------------
find_package(benchmark QUIET)
if(benchmark_FOUND)
  file(GLOB BENCHES CONFIGURE_DEPENDS bench/bench_*.cpp)
  foreach(bench_src ${BENCHES})
    get_filename_component(bench_name ${bench_src} NAME_WE)
    add_executable(${bench_name} ${bench_src})
    omni_topo_libraries_of(${bench_name} bench_libraries)
    target_link_libraries(${bench_name} ${bench_libraries} benchmark::benchmark)
    target_compile_definitions(${bench_name} PRIVATE OMNI_TOPO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
