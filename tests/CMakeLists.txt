include(GoogleTest)

add_library(hmr_test_support INTERFACE)
target_include_directories(hmr_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(hmr_test_support INTERFACE GTest::gtest GTest::gtest_main)
target_compile_definitions(hmr_test_support INTERFACE
  HMR_TEST_MODEL="${HMR_DEFAULT_MODEL_PATH}" HMR_TEST_ASSETS="${HMR_MAKEHUMAN_DIR}"
  HMR_TEST_RESOURCES="${CMAKE_SOURCE_DIR}/resources"
  HMR_TEST_FIXTURES="${CMAKE_SOURCE_DIR}/../shared/fixtures")

# hmr_test(name LABELS l... SOURCES s... DEPS d...): one GoogleTest executable per layer.
function(hmr_test name)
  cmake_parse_arguments(ARG "" "" "LABELS;SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} hmr_test_support hmr_malloc hmr_warnings)
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

hmr_test(test_core LABELS unit SOURCES engine/core/atomic_file_test.cpp engine/core/progress_test.cpp
                                       engine/core/procrustes_test.cpp engine/core/random_test.cpp
                                       engine/core/executor_test.cpp
         DEPS hmr::core)
hmr_test(test_io LABELS unit SOURCES engine/io/npy_test.cpp engine/io/mesh_io_test.cpp engine/io/json_file_test.cpp
         DEPS hmr::io PkgConfig::LIBZIP)
hmr_test(test_body LABELS unit
         SOURCES engine/body/rotation_test.cpp engine/body/body_params_test.cpp engine/body/model_npz_test.cpp
                 engine/body/lbs_test.cpp engine/body/decimate_test.cpp engine/body/hierarchy_test.cpp
         DEPS hmr::body PkgConfig::LIBZIP)
hmr_test(test_openbody LABELS integration SOURCES engine/body/openbody_test.cpp DEPS hmr::body hmr::metrics)
hmr_test(test_sim LABELS unit SOURCES engine/sim/sensor_test.cpp engine/sim/bvh_test.cpp DEPS hmr::sim)
hmr_test(test_sim_integration LABELS integration
         SOURCES engine/sim/retarget_test.cpp engine/sim/lidar_test.cpp engine/sim/synth_test.cpp DEPS hmr::sim fmt::fmt)
hmr_test(test_solve LABELS integration SOURCES engine/solve/mesh_ik_test.cpp engine/solve/lbs_jacobian_test.cpp engine/solve/fit_test.cpp engine/solve/refit_test.cpp DEPS hmr::solve hmr::sim hmr::metrics)
if(HMR_BUILD_NET)
  hmr_test(test_net LABELS integration SOURCES engine/net/net_test.cpp engine/net/procrustes_test.cpp
           engine/net/distributed_test.cpp engine/net/person_net_test.cpp
           DEPS hmr::net hmr::solve hmr::sim hmr::scene nlohmann_json::nlohmann_json)
  # procrustes_test checks a private piece of the network module (engine/net/src/network.h).
  target_include_directories(test_net PRIVATE ${CMAKE_SOURCE_DIR}/engine/net/src)
  find_package(Torch REQUIRED)  # imported targets are per directory: engine/ found it for hmr_net
  target_link_libraries(test_net PRIVATE torch)
endif()
hmr_test(test_metrics LABELS unit SOURCES engine/metrics/metrics_test.cpp DEPS hmr::metrics hmr::body)
hmr_test(test_options LABELS unit SOURCES engine/io/options_json_test.cpp
         DEPS hmr::scene hmr::sim)

# Layering: no engine layer includes or links a layer above it (tests/layering).
add_test(NAME Layering.EngineIncludesAndLinks
         COMMAND ${CMAKE_COMMAND} -DENGINE_DIR=${CMAKE_SOURCE_DIR}/engine
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.cmake)
set_tests_properties(Layering.EngineIncludesAndLinks PROPERTIES LABELS unit)

add_subdirectory(cli)
if(HMR_HAVE_WIDGETS)
  add_subdirectory(render)  # render regression tests (label render)
  add_subdirectory(gui)  # hmr-studio under Xvfb (label gui)
endif()
if(HMR_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# The scene layer with every reader plugin linked in.
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
hmr_test(test_readers LABELS unit SOURCES engine/scene/readers_datasets_test.cpp engine/scene/readers_kitti_nuscenes_test.cpp engine/scene/readers_las_test.cpp engine/scene/readers_pcd_test.cpp engine/scene/readers_ply_test.cpp engine/scene/readers_registry_test.cpp
         DEPS hmr::scene hmr_plugins ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES})
target_include_directories(test_readers SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
hmr_test(test_scene LABELS integration SOURCES engine/scene/scene_test.cpp engine/scene/engine_api_test.cpp
         engine/scene/evaluate_test.cpp engine/scene/verify_test.cpp engine/scene/track_test.cpp
         DEPS hmr::scene hmr::sim hmr_plugins)
hmr_test(test_bad_inputs LABELS unit SOURCES bad_inputs_test.cpp DEPS hmr::scene hmr::sim hmr_plugins)
target_compile_definitions(test_bad_inputs PRIVATE HMR_TEST_SOURCE="${CMAKE_CURRENT_SOURCE_DIR}")

# The studio's editing session (no Qt, no X): undo history and refit scheduling.
hmr_test(test_session LABELS unit SOURCES studio/session_test.cpp
         DEPS hmr_studio_document hmr::sim hmr_plugins)

# Durability: SIGKILL a writer of every file kind at random moments.
add_executable(durability_writer durability/durability_writer.cpp)
target_link_libraries(durability_writer PRIVATE hmr::scene hmr::sim hmr_studio_document hmr_plugins hmr_warnings hmr_malloc)
hmr_test(test_durability LABELS integration SOURCES durability/durability_test.cpp DEPS hmr::scene hmr::sim fmt::fmt)
target_compile_definitions(test_durability PRIVATE HMR_DURABILITY_WRITER="$<TARGET_FILE:durability_writer>")
add_dependencies(test_durability durability_writer)

# Resource bounds: peak memory of loading big frames, in a fresh process.
add_executable(load_frame durability/load_frame.cpp)
target_link_libraries(load_frame PRIVATE hmr::scene hmr_plugins hmr_warnings hmr_malloc)
hmr_test(test_resource_bounds LABELS integration SOURCES durability/resource_bounds_test.cpp
         DEPS hmr::pointcloud)
target_compile_definitions(test_resource_bounds PRIVATE HMR_LOAD_FRAME="$<TARGET_FILE:load_frame>")
add_dependencies(test_resource_bounds load_frame)

# A real single-node Slurm (slurm-wlm, munge) running hmr run as a 3-task array job, merged and
# compared with a local run (scripts/slurm/selftest.sh; exits 77, a skip, when not root).
if(NOT HMR_SANITIZE)  # the same scripts and daemons; the sanitized hmr adds nothing here
  add_test(NAME Slurm.ArrayJobEqualsALocalRun
           COMMAND ${CMAKE_SOURCE_DIR}/scripts/slurm/selftest.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(Slurm.ArrayJobEqualsALocalRun PROPERTIES LABELS integration SKIP_RETURN_CODE 77
                       TIMEOUT 900)
endif()

# cmake --install into a temp prefix; the installed hmr demo and hmr-studio --screenshot run there.
if(TARGET hmr-studio AND TARGET hmr-net AND TARGET hmr-view AND NOT HMR_SANITIZE)
  add_test(NAME Install.DemoAndStudioRunFromThePrefix
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(Install.DemoAndStudioRunFromThePrefix PROPERTIES LABELS integration TIMEOUT 600)
endif()

# The manual: docs/cli.md is the programs' --help; every screenshot shown, every link resolves.
if(TARGET hmr-studio AND TARGET hmr-view AND TARGET hmr-net)
  add_test(NAME Docs.CliReferenceIsTheProgramsHelp
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/docs_test.sh cli ${CMAKE_BINARY_DIR})
  set_tests_properties(Docs.CliReferenceIsTheProgramsHelp PROPERTIES LABELS unit)
endif()
add_test(NAME Docs.EveryScreenshotIsShownAndEveryLinkResolves
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/docs_test.sh links)
set_tests_properties(Docs.EveryScreenshotIsShownAndEveryLinkResolves PROPERTIES LABELS unit)

# The code's format: .clang-format applied everywhere, lines of at most 110 columns (a check).
find_program(HMR_CLANG_FORMAT clang-format)
find_program(HMR_GIT git)
if(HMR_CLANG_FORMAT AND HMR_GIT AND EXISTS ${CMAKE_SOURCE_DIR}/.git)
  add_test(NAME Style.ClangFormatAndLineLength COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/style_test.sh)
  set_tests_properties(Style.ClangFormatAndLineLength PROPERTIES LABELS unit)
endif()
