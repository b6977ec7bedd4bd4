# The ROS-free core library omni_topo_slam_core: every .cpp under src/core/. Included by
# CMakeLists.txt in both of its modes (the catkin build, and the plain-CMake core-only build of
# cmake/core_only.cmake), so the two never disagree about what the core is. Expects OpenCV,
# Eigen3, SQLite3 (pkg-config), yaml-cpp, nlohmann_json and Threads to have been found.
file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
add_library(omni_topo_slam_core ${CORE_SOURCES})
target_include_directories(omni_topo_slam_core PUBLIC ${PROJECT_SOURCE_DIR}/include ${SQLITE3_INCLUDE_DIRS})
target_link_libraries(omni_topo_slam_core PUBLIC ${OpenCV_LIBS} Eigen3::Eigen
                      ${SQLITE3_LIBRARIES} yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(omni_topo_slam_core PRIVATE
  OMNI_TOPO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(OMNI_TOPO_SANITIZE)
  # PUBLIC: everything linking the core (tests, tools, fuzz targets) is instrumented too. Any
  # undefined behaviour aborts (no recovery), so a test that triggers it fails. float-cast-overflow
  # is part of clang's "undefined" but not of GCC's. _GLIBCXX_ASSERTIONS adds bounds checks to
  # std::vector::operator[] and friends, which ASan misses inside a vector's capacity.
  target_compile_options(omni_topo_slam_core PUBLIC
    -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
    -fno-omit-frame-pointer)
  target_compile_definitions(omni_topo_slam_core PUBLIC _GLIBCXX_ASSERTIONS)
  target_link_options(omni_topo_slam_core PUBLIC -fsanitize=address,undefined,float-cast-overflow)
endif()
