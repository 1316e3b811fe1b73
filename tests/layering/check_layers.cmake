# The engine's layering, checked on the sources: every `#include "hmr/<dir>/<file>"` in
# engine/<layer>/{include,src} must name a header of <layer> itself or of a layer it links
# (directly or through others). The graph is read from engine/CMakeLists.txt itself: its
# hmr_engine_library() calls, in order, with their hmr::<layer> dependencies. A library may
# link only libraries defined before it (bottom to top), and none may link scene or net (the
# two top layers side by side: scene finds people, net is the only one with libtorch). A header
# belongs to the layer whose include/ folder holds it (hmr/io/point_cloud.h is pointcloud's).
#
#   cmake -DENGINE_DIR=<the engine folder> -P check_layers.cmake
#
# Fails naming each file and include (or target and dependency) that breaks the graph.
cmake_minimum_required(VERSION 3.25)  # policies for a script run with -P
set(top_layers scene net)

if(NOT IS_DIRECTORY "${ENGINE_DIR}")
  message(FATAL_ERROR "layering: ENGINE_DIR '${ENGINE_DIR}' is not a folder")
endif()
set(errors "")

# The graph: each library's direct hmr:: dependencies, then their closure.
file(READ "${ENGINE_DIR}/CMakeLists.txt" cmake_text)
string(REGEX MATCHALL "hmr_engine_library\\([^)]*\\)" libraries "${cmake_text}")
set(layers "")
foreach(library IN LISTS libraries)
  string(REGEX MATCH "^hmr_engine_library\\(([a-z]+)" _ "${library}")
  set(layer "${CMAKE_MATCH_1}")
  string(REGEX MATCHALL "hmr::[a-z]+" deps "${library}")
  set(below_${layer} "")
  foreach(dep IN LISTS deps)
    string(REPLACE "hmr::" "" dep "${dep}")
    if(dep IN_LIST top_layers)
      list(APPEND errors "engine/CMakeLists.txt: ${layer} links hmr::${dep}, a top layer nothing may link")
    elseif(NOT dep IN_LIST layers)
      list(APPEND errors "engine/CMakeLists.txt: ${layer} links hmr::${dep}, not defined before it")
    else()
      list(APPEND below_${layer} ${dep} ${below_${dep}})
    endif()
  endforeach()
  list(REMOVE_DUPLICATES below_${layer})
  list(APPEND layers ${layer})
endforeach()
if(NOT layers)
  message(FATAL_ERROR "layering: no hmr_engine_library() in ${ENGINE_DIR}/CMakeLists.txt")
endif()

# Every folder of engine/ holding files is a layer of the table.
file(GLOB entries RELATIVE "${ENGINE_DIR}" "${ENGINE_DIR}/*")
foreach(entry IN LISTS entries)
  if(IS_DIRECTORY "${ENGINE_DIR}/${entry}" AND NOT entry IN_LIST layers)
    file(GLOB_RECURSE files "${ENGINE_DIR}/${entry}/*")
    if(files)
      list(APPEND errors "engine/${entry}: a folder with no hmr_engine_library(${entry} ...) in engine/CMakeLists.txt")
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

if(errors)
  list(LENGTH errors count)
  list(JOIN errors "\n  " text)
  message(FATAL_ERROR
          "layering: ${count} break(s) of the graph in engine/CMakeLists.txt:\n  ${text}")
endif()
list(JOIN layers " " order)
message(STATUS "layering: ${checked} includes in ${ENGINE_DIR} follow the layer graph of engine/CMakeLists.txt (${order})")
