add_executable(hmr main.cpp paths_command.cpp body_command.cpp build_model_command.cpp demo_command.cpp synth_command.cpp fit_command.cpp run_command.cpp command_line.cpp motions.cpp)
target_link_libraries(hmr PRIVATE hmr_app_common hmr::body hmr::metrics hmr::sim hmr::solve hmr::scene hmr_plugins CLI11::CLI11 fmt::fmt hmr_malloc nlohmann_json::nlohmann_json hmr_warnings)
target_compile_definitions(hmr PRIVATE HMR_DEFAULT_MODEL="${HMR_DEFAULT_MODEL_PATH}"
                                       HMR_DEFAULT_ASSETS="${HMR_MAKEHUMAN_DIR}"
                                       HMR_SOURCE_RESOURCES="${CMAKE_SOURCE_DIR}/resources")
# hmr train / infer / eval: the learned engine (libtorch) lives in its own executable, hmr-net,
# which `hmr train|infer|eval` runs, so that libtorch's start-up (about 1 s) does not slow every other command.
if(HMR_BUILD_NET)
  add_executable(hmr-net train_main.cpp train_command.cpp net_commands.cpp command_line.cpp
                         run_command.cpp demo_command.cpp motions.cpp annotate_command.cpp
                         verifier_commands.cpp)
  target_link_libraries(hmr-net PRIVATE hmr_network_body hmr_studio_document hmr::net hmr::sim hmr::scene hmr::solve hmr::metrics hmr_plugins CLI11::CLI11 fmt::fmt
                        hmr_malloc nlohmann_json::nlohmann_json hmr_warnings)
  if(HMR_HAVE_WIDGETS)
    target_sources(hmr-net PRIVATE render_command.cpp)  # hmr render with the learned engine
    target_link_libraries(hmr-net PRIVATE hmr::widgets)  # and hmr eval --plot (VTK chart)
    target_compile_definitions(hmr-net PRIVATE HMR_HAVE_RENDER)
  endif()
  target_compile_definitions(hmr-net PRIVATE HMR_DEFAULT_MODEL="${HMR_DEFAULT_MODEL_PATH}"
                                               HMR_DEFAULT_ASSETS="${HMR_MAKEHUMAN_DIR}"
                                               HMR_SOURCE_RESOURCES="${CMAKE_SOURCE_DIR}/resources")
  add_dependencies(hmr hmr-net)
  target_compile_definitions(hmr PRIVATE HMR_HAVE_NET)
  target_compile_definitions(hmr-net PRIVATE HMR_HAVE_NET HMR_POINT_NET)
else()
  target_sources(hmr PRIVATE verifier_commands.cpp)
endif()
install(TARGETS hmr RUNTIME DESTINATION bin)
if(TARGET hmr-net)
  install(TARGETS hmr-net RUNTIME DESTINATION bin)
endif()
# hmr render: the scene layer (VTK) is linked only here, through render_command.cpp.
if(HMR_HAVE_WIDGETS)
  target_sources(hmr PRIVATE render_command.cpp)
  target_link_libraries(hmr PRIVATE hmr::widgets)
  target_compile_definitions(hmr PRIVATE HMR_HAVE_RENDER)
endif()
