# The engine's layering, checked on the sources: every `#include "hmr/<dir>/<file>"` in
# engine/<layer>/{include,src} must name a header of <layer> itself or of a layer below it, and
# each hmr_engine_library() in engine/CMakeLists.txt may link only those layers. The graph is
# the one engine/CMakeLists.txt documents (bottom to top); a header belongs to the layer whose
# include/ folder holds it (hmr/io/point_cloud.h is the pointcloud layer's).
#
#   cmake -DENGINE_DIR=<the engine folder> -P check_layers.cmake
#
# Fails naming each file and include (or target and dependency) that breaks the graph.
cmake_minimum_required(VERSION 3.25)  # policies for a script run with -P
set(layers core io pointcloud body metrics frame sim solve scene net)
set(below_core "")
set(below_io core)
set(below_pointcloud io core)
set(below_body io core)
set(below_metrics core)
set(below_frame body pointcloud io core)
set(below_sim frame body pointcloud io core)
set(below_solve body pointcloud io core)
set(below_scene solve metrics frame body pointcloud io core)
set(below_net solve body pointcloud io core)

if(NOT IS_DIRECTORY "${ENGINE_DIR}")
  message(FATAL_ERROR "layering: ENGINE_DIR '${ENGINE_DIR}' is not a folder")
endif()
set(errors "")

# Every folder of engine/ holding files is a layer of the table.
file(GLOB entries RELATIVE "${ENGINE_DIR}" "${ENGINE_DIR}/*")
foreach(entry IN LISTS entries)
  if(IS_DIRECTORY "${ENGINE_DIR}/${entry}" AND NOT entry IN_LIST layers)
    file(GLOB_RECURSE files "${ENGINE_DIR}/${entry}/*")
    if(files)
      list(APPEND errors "engine/${entry}: a layer missing from tests/layering/check_layers.cmake")
    endif()
  endif()
endforeach()

# Which layer owns each public header.
foreach(layer IN LISTS layers)
  file(GLOB_RECURSE headers RELATIVE "${ENGINE_DIR}/${layer}/include"
       "${ENGINE_DIR}/${layer}/include/hmr/*")
  foreach(header IN LISTS headers)
    set("owner_${header}" ${layer})
  endforeach()
endforeach()

# The includes.
set(checked 0)
foreach(layer IN LISTS layers)
  file(GLOB_RECURSE sources RELATIVE "${ENGINE_DIR}"
       "${ENGINE_DIR}/${layer}/include/*" "${ENGINE_DIR}/${layer}/src/*")
  foreach(source IN LISTS sources)
    file(STRINGS "${ENGINE_DIR}/${source}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*[\"<]hmr/")
    foreach(line IN LISTS lines)
      if(NOT line MATCHES "include[ \t]*[\"<](hmr/[^\">]+)[\">]")
        continue()
      endif()
      set(header "${CMAKE_MATCH_1}")
      math(EXPR checked "${checked} + 1")
      set(owner "${owner_${header}}")
      if(owner STREQUAL "")
        list(APPEND errors "engine/${source}: includes \"${header}\", no engine layer's header")
      elseif(NOT owner STREQUAL layer AND NOT owner IN_LIST below_${layer})
        set(visible ${layer} ${below_${layer}})
        list(JOIN visible " " visible)
        set(error "engine/${source}: includes \"${header}\" of layer '${owner}'")
        list(APPEND errors "${error} ('${layer}' may include: ${visible})")
      endif()
    endforeach()
  endforeach()
endforeach()
if(checked EQUAL 0)
  list(APPEND errors "no hmr/ include found under ${ENGINE_DIR}: wrong folder?")
endif()

# The link graph of engine/CMakeLists.txt.
file(READ "${ENGINE_DIR}/CMakeLists.txt" cmake_text)
string(REGEX MATCHALL "hmr_engine_library\\([^)]*\\)" libraries "${cmake_text}")
set(defined "")
foreach(library IN LISTS libraries)
  string(REGEX MATCH "^hmr_engine_library\\(([a-z]+)" _ "${library}")
  set(layer "${CMAKE_MATCH_1}")
  list(APPEND defined ${layer})
  if(NOT layer IN_LIST layers)
    list(APPEND errors "engine/CMakeLists.txt: library '${layer}' is not a layer of the table")
    continue()
  endif()
  string(REGEX MATCHALL "hmr::[a-z]+" deps "${library}")
  foreach(dep IN LISTS deps)
    string(REPLACE "hmr::" "" dep "${dep}")
    if(NOT dep IN_LIST below_${layer})
      list(APPEND errors "engine/CMakeLists.txt: ${layer} links hmr::${dep}, not below it")
    endif()
  endforeach()
endforeach()
foreach(layer IN LISTS layers)
  if(NOT layer IN_LIST defined)
    list(APPEND errors "engine/CMakeLists.txt: no hmr_engine_library(${layer} ...) found")
  endif()
endforeach()

if(errors)
  list(LENGTH errors count)
  list(JOIN errors "\n  " text)
  message(FATAL_ERROR
          "layering: ${count} break(s) of the graph in engine/CMakeLists.txt:\n  ${text}")
endif()
message(STATUS "layering: ${checked} includes in ${ENGINE_DIR} follow the layer graph")
