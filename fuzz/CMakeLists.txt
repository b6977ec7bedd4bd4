# libFuzzer targets of the core (clang only; added by cmake/core_only.cmake with OMNI_TOPO_FUZZ).
# The core is compiled with -fsanitize=fuzzer-no-link plus ASan + UBSan (OMNI_TOPO_SANITIZE);
# each target adds libFuzzer's main. scripts/fuzz builds and runs them.
foreach(target fuzz_image fuzz_map_json fuzz_map_store)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} omni_topo_slam_core)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()

# The seed corpora, from valid inputs (a plain executable: no libFuzzer main).
add_executable(make_fuzz_seeds make_fuzz_seeds.cpp)
target_link_libraries(make_fuzz_seeds omni_topo_slam_core)
