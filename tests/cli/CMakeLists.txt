# End-to-end tests of the hmr command line on real files.
add_executable(test_cli cli_body_test.cpp cli_demo_test.cpp cli_fit_test.cpp cli_net_test.cpp cli_run_test.cpp
                        cli_synth_test.cpp scale_out_test.cpp)
target_link_libraries(test_cli PRIVATE hmr::io hmr::sim hmr_studio_document hmr_test_support hmr_warnings fmt::fmt)
target_compile_definitions(test_cli PRIVATE HMR_EXE="$<TARGET_FILE:hmr>" HMR_CLI_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                            HMR_SOURCE_RESOURCES="${CMAKE_SOURCE_DIR}/resources")
add_dependencies(test_cli hmr)
gtest_discover_tests(test_cli PROPERTIES LABELS integration)
if(HMR_BUILD_NET)
  target_compile_definitions(test_cli PRIVATE HMR_HAVE_NET)  # hmr train / infer / eval (hmr-net)
endif()

