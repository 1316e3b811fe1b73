# The scene layer (no Qt): engine data -> VTK scenes, headless (Mesa surfaceless EGL) or into a
# caller's OpenGL context. VTK headers stay in src/; public headers see only the engine.
# HMR_BUILD_TOOLS=OFF (the asan preset) leaves it out: VTK and Mesa are not built with sanitizers.
option(HMR_BUILD_TOOLS "Build the scene layer and hmr render (VTK, EGL)" ON)
if(NOT HMR_BUILD_TOOLS)
  set(HMR_HAVE_WIDGETS OFF PARENT_SCOPE)
  return()
endif()
find_package(VTK COMPONENTS CommonCore CommonDataModel RenderingCore RenderingOpenGL2
             RenderingFreeType RenderingAnnotation FiltersCore ChartsCore ViewsContext2D
             RenderingContextOpenGL2 InteractionStyle QUIET)
pkg_check_modules(EGL IMPORTED_TARGET egl)
find_package(OpenGL COMPONENTS OpenGL)  # libOpenGL (glvnd): the GL calls made here
find_package(PNG)
if(NOT VTK_FOUND OR NOT EGL_FOUND OR NOT PNG_FOUND)
  message(STATUS "VTK, EGL or libpng not found: the scene layer and hmr render are not built")
  set(HMR_HAVE_WIDGETS OFF PARENT_SCOPE)
  return()
endif()
set(HMR_HAVE_WIDGETS ON PARENT_SCOPE)

add_library(hmr_widgets STATIC src/image.cpp src/scene.cpp src/renderer.cpp src/renderer_layouts.cpp
                               src/drawing_colours.cpp src/drawing_actors.cpp src/drawing_cameras.cpp src/chart.cpp)
add_library(hmr::widgets ALIAS hmr_widgets)
target_include_directories(hmr_widgets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmr_widgets PUBLIC hmr::scene hmr::metrics hmr::body
                      PRIVATE ${VTK_LIBRARIES} PkgConfig::EGL OpenGL::OpenGL PNG::PNG fmt::fmt hmr_warnings)
vtk_module_autoinit(TARGETS hmr_widgets MODULES ${VTK_LIBRARIES})
