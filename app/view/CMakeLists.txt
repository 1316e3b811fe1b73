# hmr-view: the light viewer (GLFW 3.3, X11; Dear ImGui 1.86's static library with its GLFW and
# OpenGL 3 backends) over the scene layer.
pkg_check_modules(IMGUI IMPORTED_TARGET imgui)
pkg_check_modules(GLFW IMPORTED_TARGET glfw3)
if(NOT IMGUI_FOUND OR NOT GLFW_FOUND)
  message(STATUS "Dear ImGui or GLFW not found: hmr-view is not built")
  return()
endif()
find_package(OpenGL COMPONENTS OpenGL)
add_executable(hmr-view main.cpp)
target_include_directories(hmr-view SYSTEM PRIVATE ${IMGUI_INCLUDE_DIRS})
target_link_libraries(hmr-view PRIVATE hmr::widgets hmr::scene hmr_app_common hmr_plugins PkgConfig::IMGUI PkgConfig::GLFW
                      OpenGL::OpenGL CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json hmr_malloc hmr_warnings)
install(TARGETS hmr-view RUNTIME DESTINATION bin)
