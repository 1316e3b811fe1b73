# Readers for LiDAR frames and dataset layouts (see README.md here). Each plugin is a folder
# with its sources and a CMakeLists.txt calling hmr_reader_plugin(); it registers itself with
# the engine's ReaderRegistry (HMR_REGISTER_READER / HMR_REGISTER_LAYOUT), so adding one is its
# folder plus one add_subdirectory() line below. Programs get every plugin by linking
# hmr_plugins.
add_library(hmr_plugins INTERFACE)

# hmr_reader_plugin(name SOURCES s... [DEPS d...]): an object library whose objects (and so
# their registrations) are linked into every program that links hmr_plugins.
function(hmr_reader_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(hmr_plugin_${name} OBJECT ${ARG_SOURCES})
  target_link_libraries(hmr_plugin_${name} PUBLIC hmr::frame PRIVATE hmr_warnings fmt::fmt ${ARG_DEPS})
  target_link_libraries(hmr_plugins INTERFACE hmr_plugin_${name} $<TARGET_OBJECTS:hmr_plugin_${name}>)
endfunction()

add_subdirectory(pcd)
add_subdirectory(ply)
add_subdirectory(kitti)
add_subdirectory(las)
add_subdirectory(datasets)
