add_subdirectory(common)  # resources, engines, the network body: shared by every program
add_subdirectory(cli)
if(HMR_HAVE_WIDGETS)
  add_subdirectory(view)  # hmr-view, the light viewer
endif()
add_subdirectory(studio)  # hmr-studio, the desktop application (its document in every build)
