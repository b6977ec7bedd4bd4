# libFuzzer targets of the core (clang only; added by cmake/core_only.cmake with OMNI_TOPO_FUZZ).
# The core is compiled with -fsanitize=fuzzer-no-link plus ASan + UBSan (OMNI_TOPO_SANITIZE);
# each target adds libFuzzer's main. scripts/fuzz builds and runs them.
foreach(target fuzz_image fuzz_map_json fuzz_map_store)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} omni_topo_slam_core)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()

# fuzz_ros_image: the node's image conversions (src/ros/image_conversions.cpp, compiled here as
# it is, instrumented like the core) in front of the core. They need only Debian's ROS headers
# and cv_bridge (scripts/setup installs them), not catkin or the package's generated messages.
find_path(OMNI_TOPO_SENSOR_MSGS_INCLUDE sensor_msgs/Image.h)
find_path(OMNI_TOPO_CV_BRIDGE_INCLUDE cv_bridge/cv_bridge.h)
find_library(OMNI_TOPO_CV_BRIDGE_LIB cv_bridge)
find_library(OMNI_TOPO_ROSTIME_LIB rostime)
foreach(found OMNI_TOPO_SENSOR_MSGS_INCLUDE OMNI_TOPO_CV_BRIDGE_INCLUDE OMNI_TOPO_CV_BRIDGE_LIB OMNI_TOPO_ROSTIME_LIB)
  if(NOT ${found})
    message(FATAL_ERROR "fuzz_ros_image needs sensor_msgs and cv_bridge (${found} not found): run scripts/setup")
  endif()
endforeach()
add_library(omni_topo_slam_image_conversions STATIC ${PROJECT_SOURCE_DIR}/src/ros/image_conversions.cpp)
target_include_directories(omni_topo_slam_image_conversions PUBLIC
  ${OMNI_TOPO_SENSOR_MSGS_INCLUDE} ${OMNI_TOPO_CV_BRIDGE_INCLUDE})
target_link_libraries(omni_topo_slam_image_conversions PUBLIC omni_topo_slam_core ${OMNI_TOPO_CV_BRIDGE_LIB}
                      ${OMNI_TOPO_ROSTIME_LIB})
add_executable(fuzz_ros_image fuzz_ros_image.cpp)
target_link_libraries(fuzz_ros_image omni_topo_slam_image_conversions)
target_compile_options(fuzz_ros_image PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_ros_image PRIVATE -fsanitize=fuzzer)

# The seed corpora, from valid inputs (a plain executable: no libFuzzer main).
add_executable(make_fuzz_seeds make_fuzz_seeds.cpp)
target_link_libraries(make_fuzz_seeds omni_topo_slam_image_conversions)
