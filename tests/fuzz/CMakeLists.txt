# libFuzzer harnesses, one per parser. Adding a harness for a new parser is one line:
#   hmr_fuzzer(<name> DEPS <libraries>)   # source fuzz_<name>.cpp
# With HMR_FUZZ (clang, the `fuzz` preset) each becomes `fuzz_<name>`, run by scripts/fuzz.sh
# over seeds from `make_fuzz_seeds`. In test builds each becomes `replay_<name>` and a test
# that replays tests/fuzz/regressions/<name>/ (inputs that once crashed) and the bad-input
# corpus tests/data/bad_inputs/ through it.
if(HMR_FUZZ)
  add_custom_target(fuzzers)
endif()

function(hmr_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  set(source ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  if(HMR_FUZZ)
    add_executable(fuzz_${name} ${source})
    target_link_libraries(fuzz_${name} PRIVATE ${ARG_DEPS})
    target_include_directories(fuzz_${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzzers fuzz_${name})
  endif()
  if(HMR_BUILD_TESTS)
    add_executable(replay_${name} ${source} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
    target_link_libraries(replay_${name} PRIVATE ${ARG_DEPS} hmr_warnings hmr_malloc)
    add_test(NAME FuzzReplay.${name}
             COMMAND replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}
                     ${CMAKE_SOURCE_DIR}/tests/data/bad_inputs)
    set_tests_properties(FuzzReplay.${name} PROPERTIES LABELS unit)
  endif()
endfunction()

hmr_fuzzer(npy DEPS hmr::io)
hmr_fuzzer(npz DEPS hmr::solve)
hmr_fuzzer(pcd DEPS hmr::scene hmr_plugins)
hmr_fuzzer(ply DEPS hmr::scene hmr_plugins)
hmr_fuzzer(obj DEPS hmr::io)
hmr_fuzzer(kitti DEPS hmr::scene hmr_plugins)
hmr_fuzzer(nuscenes DEPS hmr::scene hmr_plugins)
hmr_fuzzer(las DEPS hmr::scene hmr_plugins)
hmr_fuzzer(bvh DEPS hmr::sim)
hmr_fuzzer(config_json DEPS hmr::solve hmr::sim)
hmr_fuzzer(result_json DEPS hmr::scene)
hmr_fuzzer(dataset_json DEPS hmr::scene hmr_plugins)

if(HMR_BUILD_TESTS)
  # Seed corpora, written with the project's writers (scripts/fuzz.sh runs it).
  find_package(PCL 1.13 REQUIRED COMPONENTS common io)
  add_executable(make_fuzz_seeds make_seeds.cpp)
  target_link_libraries(make_fuzz_seeds PRIVATE hmr::scene hmr::sim hmr_test_support hmr_warnings
                        ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES})
  target_include_directories(make_fuzz_seeds SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
endif()
