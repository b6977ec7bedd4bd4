# The plain-CMake mode of CMakeLists.txt (-DOMNI_TOPO_CORE_ONLY=ON): no catkin, no ROS; only the
# ROS-free libraries (core, eval, synth: cmake/libraries.cmake) and the unit tests
# (test/core/test_*.cpp, one ctest each), and with -DOMNI_TOPO_FUZZ=ON (clang only) instead the
# libFuzzer targets of fuzz/. scripts/sanitize and
# scripts/fuzz configure it with OMNI_TOPO_SANITIZE=ON in build folders of their own.
include(${CMAKE_CURRENT_LIST_DIR}/libraries.cmake)

if(OMNI_TOPO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "OMNI_TOPO_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  # Coverage instrumentation of the core, which the fuzz targets link with libFuzzer. No fuzz
  # target uses eval or synth: they are not built here.
  target_compile_options(omni_topo_slam_core PUBLIC -fsanitize=fuzzer-no-link)
  set_target_properties(omni_topo_slam_eval omni_topo_slam_synth PROPERTIES EXCLUDE_FROM_ALL ON)
  add_subdirectory(${PROJECT_SOURCE_DIR}/fuzz ${CMAKE_BINARY_DIR}/fuzz)
else()
  find_package(GTest REQUIRED)
  enable_testing()
  set(OMNI_TOPO_TEST_XML_DIR ${CMAKE_BINARY_DIR}/test_results)
  # Tests left out of this build (scripts/sanitize names those that take minutes under the
  # sanitizers); the catkin build still runs every one.
  set(OMNI_TOPO_SKIP_TESTS "" CACHE STRING "test/core tests not built here (names, ;-separated)")
  file(GLOB CORE_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/core/test_*.cpp)
  foreach(test_src ${CORE_TESTS})
    get_filename_component(test_name ${test_src} NAME_WE)
    if(test_name IN_LIST OMNI_TOPO_SKIP_TESTS)
      continue()
    endif()
    add_executable(${test_name} ${test_src})
    omni_topo_libraries_of(${test_name} test_libraries)
    target_link_libraries(${test_name} ${test_libraries} GTest::gtest_main)
    target_compile_definitions(${test_name} PRIVATE OMNI_TOPO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    add_test(NAME ${test_name}
             COMMAND ${test_name} --gtest_output=xml:${OMNI_TOPO_TEST_XML_DIR}/${test_name}.xml)
  endforeach()
endif()
