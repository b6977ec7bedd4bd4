# The three ROS-free libraries, each built from its own folder:
#   omni_topo_slam_core   src/core/   what the node runs: segmentation, features, matching, mapping,
#                                     the pipeline, storage, parameters, logging, debug drawing
#   omni_topo_slam_eval   src/eval/   scoring maps against ground truth: metrics, sweeps, reports,
#                                     map plots; uses the core's map types and calls its file I/O
#                                     (storage/atomic_file.h)
#   omni_topo_slam_synth  src/synth/  the synthetic worlds and their sequences; calls no function of
#                                     the others, but its interface holds the core's types (Pose2D)
#                                     and eval's GroundTruthFrame, so it links both (PUBLIC)
# Dependencies go one way: synth -> eval -> core; the core includes neither (no file under
# include/omni_topo_slam/core or src/core names an eval/ or synth/ header).
# Included by CMakeLists.txt in both of its modes (the catkin build, and the plain-CMake
# core-only build of cmake/core_only.cmake), so the two never disagree about what each library is. Expects OpenCV, Eigen3, SQLite3 (pkg-config), yaml-cpp,
# nlohmann_json and Threads to have been found.
file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
add_library(omni_topo_slam_core ${CORE_SOURCES})
target_include_directories(omni_topo_slam_core PUBLIC ${PROJECT_SOURCE_DIR}/include ${SQLITE3_INCLUDE_DIRS})
target_link_libraries(omni_topo_slam_core PUBLIC ${OpenCV_LIBS} Eigen3::Eigen
                      ${SQLITE3_LIBRARIES} yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(omni_topo_slam_core PRIVATE
  OMNI_TOPO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(OMNI_TOPO_SANITIZE)
  # PUBLIC: everything linking the core (eval, synth, tests, tools, fuzz targets) is instrumented
  # too. Any undefined behaviour aborts (no recovery), so a test that triggers it fails.
  # float-cast-overflow is part of clang's "undefined" but not of GCC's. _GLIBCXX_ASSERTIONS adds
  # bounds checks to std::vector::operator[] and friends, which ASan misses inside a vector's capacity.
  target_compile_options(omni_topo_slam_core PUBLIC
    -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
    -fno-omit-frame-pointer)
  target_compile_definitions(omni_topo_slam_core PUBLIC _GLIBCXX_ASSERTIONS)
  target_link_options(omni_topo_slam_core PUBLIC -fsanitize=address,undefined,float-cast-overflow)
endif()

file(GLOB EVAL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/eval/*.cpp)
add_library(omni_topo_slam_eval ${EVAL_SOURCES})
target_link_libraries(omni_topo_slam_eval PUBLIC omni_topo_slam_core)

file(GLOB SYNTH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/synth/*.cpp)
add_library(omni_topo_slam_synth ${SYNTH_SOURCES})
target_link_libraries(omni_topo_slam_synth PUBLIC omni_topo_slam_eval omni_topo_slam_core)

# What a test of test/core or a benchmark of bench/ links, by its name: the core, plus eval and
# synth for those that use them (one that calls eval or synth without being named here fails to
# link).
set(OMNI_TOPO_EVAL_USERS test_map_json test_merge test_metrics test_quality_regression)
set(OMNI_TOPO_SYNTH_USERS test_merge test_quality_regression test_real_photos test_synth bench_pipeline bench_synth)
function(omni_topo_libraries_of name out_var)
  set(libraries)
  if(name IN_LIST OMNI_TOPO_SYNTH_USERS)
    list(APPEND libraries omni_topo_slam_synth)
  endif()
  if(name IN_LIST OMNI_TOPO_EVAL_USERS)
    list(APPEND libraries omni_topo_slam_eval)
  endif()
  list(APPEND libraries omni_topo_slam_core)
  set(${out_var} ${libraries} PARENT_SCOPE)
endfunction()
