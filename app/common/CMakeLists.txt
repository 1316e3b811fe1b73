# What hmr, hmr-net and hmr-studio share without CLI11 or Qt: finding the resources, the engine
# by name, crops through the reader registry (hmr_app_common), and the learned engine as the
# scene pipeline takes it (hmr_network_body, libtorch through engine/net).
add_library(hmr_app_common STATIC resources.cpp)
target_include_directories(hmr_app_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hmr_app_common PUBLIC hmr::scene hmr::frame PRIVATE fmt::fmt hmr_warnings)
target_compile_definitions(hmr_app_common PRIVATE HMR_DEFAULT_MODEL="${HMR_DEFAULT_MODEL_PATH}"
                           HMR_DEFAULT_ASSETS="${HMR_MAKEHUMAN_DIR}"
                           HMR_SOURCE_RESOURCES="${CMAKE_SOURCE_DIR}/resources")
if(HMR_BUILD_NET)
  target_compile_definitions(hmr_app_common PRIVATE HMR_HAVE_NET)  # resolveEngine's "auto"
  add_library(hmr_network_body STATIC network_body.cpp network_loader.cpp)
  target_include_directories(hmr_network_body PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(hmr_network_body PUBLIC hmr_app_common hmr::net hmr::scene PRIVATE hmr_warnings)
endif()
