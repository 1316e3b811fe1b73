# hmr-studio: the Qt 5 desktop application over the scene layer (widgets/) and the engine.
# The document (frames, corrections, the project file) has no Qt and no VTK: the durability test
# writes projects through it in every build, the sanitizer one included.
add_library(hmr_studio_document STATIC document.cpp session.cpp session_tracks.cpp)
target_include_directories(hmr_studio_document PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hmr_studio_document PUBLIC hmr::scene fmt::fmt nlohmann_json::nlohmann_json
                      Threads::Threads PRIVATE hmr_warnings)
find_package(Qt5 COMPONENTS Widgets Concurrent Test QUIET)
if(NOT Qt5_FOUND OR NOT HMR_HAVE_WIDGETS)
  message(STATUS "Qt 5 or the scene layer missing: hmr-studio is not built")
  return()
endif()
set(CMAKE_AUTOMOC ON)
# Everything but main(): the GUI tests drive the same window.
add_library(hmr_studio STATIC render_view.cpp main_window.cpp main_window_menus.cpp main_window_files.cpp
                              main_window_persons.cpp main_window_tracks.cpp failure_panel.cpp
                              track_panel.cpp)
target_include_directories(hmr_studio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hmr_studio PUBLIC hmr_studio_document hmr_app_common hmr::widgets hmr::scene hmr_plugins
                      Qt5::Widgets Qt5::Concurrent fmt::fmt nlohmann_json::nlohmann_json PRIVATE hmr_warnings)
target_compile_definitions(hmr_studio PUBLIC HMR_VERSION="${PROJECT_VERSION}")
if(TARGET hmr_network_body)  # the learned engine (hmr-studio --engine; default lidar-hmr)
  target_link_libraries(hmr_studio PUBLIC hmr_network_body)
  target_compile_definitions(hmr_studio PUBLIC HMR_HAVE_NET)
endif()
add_executable(hmr-studio main.cpp)
target_link_libraries(hmr-studio PRIVATE hmr_studio hmr_malloc hmr_warnings)
set(HMR_HAVE_STUDIO ON PARENT_SCOPE)
install(TARGETS hmr-studio RUNTIME DESTINATION bin)
install(FILES hmr-studio.desktop DESTINATION share/applications)
