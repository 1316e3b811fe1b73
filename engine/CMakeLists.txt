# Engine layers, bottom to top; a layer links only the layers below it.
#   core -> io (+ pointcloud: PCD through PCL) -> body -> metrics, sim -> solve -> scene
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
  SOURCES src/core/error.cpp src/core/atomic_file.cpp src/core/progress.cpp src/core/random.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)

hmr_engine_library(io
  SOURCES src/io/npy.cpp src/io/npz.cpp src/io/mapped_file.cpp src/io/ply.cpp src/io/mesh_io.cpp src/io/json_file.cpp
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

find_package(embree 3 REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common io search kdtree segmentation)
hmr_engine_library(pointcloud
  SOURCES src/io/point_cloud.cpp
  PUBLIC_DEPS hmr::io Eigen3::Eigen
  PRIVATE_DEPS ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES} fmt::fmt)
target_include_directories(hmr_pointcloud SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

hmr_engine_library(sim
  SOURCES src/sim/sensor.cpp src/sim/ray_scene.cpp src/sim/lidar.cpp src/sim/bvh.cpp
          src/sim/pose_sampler.cpp src/sim/world.cpp src/sim/person_synth.cpp src/sim/scene_synth.cpp
  PUBLIC_DEPS hmr::body hmr::pointcloud
  PRIVATE_DEPS embree fmt::fmt)

find_package(Ceres REQUIRED)
hmr_engine_library(solve
  SOURCES src/solve/mesh_ik.cpp src/solve/lbs_jacobian.cpp src/solve/pose_prior.cpp src/solve/fit.cpp
  PUBLIC_DEPS hmr::sim
  PRIVATE_DEPS Ceres::ceres fmt::fmt)

# Finding people and running the engine on frames; readers register from plugins/.
hmr_engine_library(scene
  SOURCES src/scene/reader.cpp src/scene/localize.cpp src/scene/pipeline.cpp src/scene/batch.cpp
  PUBLIC_DEPS hmr::solve hmr::metrics
  PRIVATE_DEPS ${PCL_COMMON_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
               ${PCL_SEGMENTATION_LIBRARIES} fmt::fmt)
target_include_directories(hmr_scene SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
