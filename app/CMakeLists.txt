add_subdirectory(cli)

# Screenshot tool (VTK, needs X: run under xvfb-run when headless).
option(HMR_BUILD_TOOLS "Build the screenshot renderer (VTK)" ON)
if(HMR_BUILD_TOOLS)
  find_package(VTK COMPONENTS CommonCore RenderingCore RenderingOpenGL2 RenderingFreeType
               InteractionStyle FiltersCore IOImage QUIET)
  if(VTK_FOUND)
    add_executable(hmr-render-mesh tools/render_mesh.cpp)
    target_link_libraries(hmr-render-mesh PRIVATE hmr::io hmr::pointcloud CLI11::CLI11 ${VTK_LIBRARIES} hmr_warnings)
    vtk_module_autoinit(TARGETS hmr-render-mesh MODULES ${VTK_LIBRARIES})
  else()
    message(STATUS "VTK not found: hmr-render-mesh is not built")
  endif()
endif()
