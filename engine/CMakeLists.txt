# Engine layers, bottom to top; a layer links only the layers below it.
#   core -> io -> body -> metrics
# No target here links Qt, ImGui or GLFW.
function(hmr_engine_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(hmr_${name} STATIC ${ARG_SOURCES})
  add_library(hmr::${name} ALIAS hmr_${name})
  target_include_directories(hmr_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                             PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(hmr_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE hmr_warnings ${ARG_PRIVATE_DEPS})
endfunction()

hmr_engine_library(core
  SOURCES src/core/error.cpp src/core/atomic_file.cpp src/core/progress.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)

hmr_engine_library(io
  SOURCES src/io/npy.cpp src/io/npz.cpp src/io/mesh_io.cpp src/io/json_file.cpp
  PUBLIC_DEPS hmr::core nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::LIBZIP fmt::fmt)

hmr_engine_library(body
  SOURCES src/body/rotation.cpp src/body/body_model.cpp src/body/body_params.cpp
          src/body/model_npz.cpp src/body/hierarchy.cpp src/body/decimate.cpp
          src/body/nnls.cpp src/body/makehuman_assets.cpp src/body/openbody_builder.cpp
  PUBLIC_DEPS hmr::io Eigen3::Eigen
  PRIVATE_DEPS ZLIB::ZLIB fmt::fmt)

hmr_engine_library(metrics
  SOURCES src/metrics/metrics.cpp
  PUBLIC_DEPS hmr::body Eigen3::Eigen)
