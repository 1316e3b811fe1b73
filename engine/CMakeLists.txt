# Engine layers, bottom to top; each is one folder (<layer>/include/hmr/..., <layer>/src) and
# one target that sees only its own headers and those of the layers it links:
#   core -> io -> pointcloud (PCD through PCL)
#              -> body -> metrics
#                      -> frame (frames, readers; + pointcloud)
#                      -> sim (+ pointcloud, frame) -> (tools only)
#                      -> solve (+ pointcloud)
#                      -> net (+ pointcloud, solve; the learned engine, the only layer with libtorch)
#   scene (finding people, the pipeline, batch runs) -> solve, metrics, frame
# No target here links Qt, ImGui or GLFW. tests/layering checks the includes against this.
function(hmr_engine_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  list(TRANSFORM ARG_SOURCES PREPEND ${name}/src/)
  add_library(hmr_${name} STATIC ${ARG_SOURCES})
  add_library(hmr::${name} ALIAS hmr_${name})
  target_include_directories(hmr_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/${name}/include
                             PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/${name}/src)
  target_link_libraries(hmr_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE hmr_warnings ${ARG_PRIVATE_DEPS})
endfunction()

hmr_engine_library(core
  SOURCES error.cpp atomic_file.cpp progress.cpp random.cpp executor.cpp control.cpp
          procrustes.cpp log.cpp
  PUBLIC_DEPS Eigen3::Eigen Threads::Threads spdlog::spdlog  # hmr/core/log.h is spdlog's logger
  PRIVATE_DEPS fmt::fmt)

hmr_engine_library(io
  SOURCES npy.cpp npz.cpp mapped_file.cpp ply.cpp mesh_io.cpp json_file.cpp
  PUBLIC_DEPS hmr::core nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::LIBZIP fmt::fmt)

find_package(PCL 1.13 REQUIRED COMPONENTS common io search kdtree segmentation)
hmr_engine_library(pointcloud
  SOURCES point_cloud.cpp
  PUBLIC_DEPS hmr::io Eigen3::Eigen
  PRIVATE_DEPS ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES} fmt::fmt)
target_include_directories(hmr_pointcloud SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

hmr_engine_library(body
  SOURCES rotation.cpp body_model.cpp body_params.cpp model_npz.cpp hierarchy.cpp decimate.cpp
          nnls.cpp makehuman_assets.cpp openbody_builder.cpp joint_limits.cpp keypoints.cpp
  PUBLIC_DEPS hmr::io Eigen3::Eigen
  PRIVATE_DEPS ZLIB::ZLIB fmt::fmt)

hmr_engine_library(metrics
  SOURCES metrics.cpp
  PUBLIC_DEPS hmr::core Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)

# Frames and the reader registry; reader plugins link only this.
hmr_engine_library(frame
  SOURCES reader.cpp frame.cpp boxes.cpp
  PUBLIC_DEPS hmr::body hmr::pointcloud
  PRIVATE_DEPS fmt::fmt)

find_package(embree 3 REQUIRED)
hmr_engine_library(sim
  SOURCES sensor.cpp ray_scene.cpp lidar.cpp bvh.cpp pose_sampler.cpp world.cpp street.cpp person_synth.cpp
          scene_synth.cpp
  PUBLIC_DEPS hmr::body hmr::pointcloud hmr::frame
  PRIVATE_DEPS embree fmt::fmt)

# Debian's Ceres target names ATLAS's libf77blas and libatlas (its build's BLAS), and the
# FindBLAS its config runs prefers them when libatlas-base-dev is installed. Linked into
# every executable, they came before libblas.so.3 and took libtorch's sgemm: the network ran on
# ATLAS (about 41 GFLOP/s here) instead of the OpenBLAS that the libblas.so.3 alternative
# selects (about 365). Ceres keeps them as its own dependencies; we link libblas.so.3 and
# liblapack.so.3, which the alternatives resolve at run time (Net.SgemmIsTheSelectedBlas).
set(BLA_VENDOR Generic)
find_package(Ceres REQUIRED)
get_target_property(_hmr_ceres_libs Ceres::ceres INTERFACE_LINK_LIBRARIES)
list(FILTER _hmr_ceres_libs EXCLUDE REGEX "libf77blas|libatlas")
set_target_properties(Ceres::ceres PROPERTIES INTERFACE_LINK_LIBRARIES "${_hmr_ceres_libs}")
hmr_engine_library(solve
  SOURCES mesh_ik.cpp lbs_jacobian.cpp pose_prior.cpp fit.cpp refit.cpp near_points.cpp
  PUBLIC_DEPS hmr::body hmr::pointcloud
  PRIVATE_DEPS Ceres::ceres fmt::fmt)

# Finding people and running the engine on frames; readers come from plugins/.
hmr_engine_library(scene
  SOURCES localize.cpp verify.cpp pipeline.cpp batch.cpp frame_source.cpp track.cpp
          track_export.cpp
  PUBLIC_DEPS hmr::solve hmr::metrics hmr::frame
  PRIVATE_DEPS ${PCL_COMMON_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
               ${PCL_SEGMENTATION_LIBRARIES} fmt::fmt)
target_include_directories(hmr_scene SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

# The learned engine (LiDAR-HMR: PRN, MRN, MeshIK) in libtorch, CPU; torch stays in its sources.
if(HMR_BUILD_NET)
  find_package(Torch REQUIRED)
  hmr_engine_library(net
    SOURCES config.cpp network.cpp network_ik.cpp network_losses.cpp network_weights.cpp lidar_hmr.cpp
            trainer.cpp distributed.cpp collective.cpp person_net.cpp
    PUBLIC_DEPS hmr::body hmr::pointcloud
    PRIVATE_DEPS hmr::solve torch fmt::fmt)
  # Data-parallel training on c10d's Gloo process group: Debian's libtorch_cpu has it, its
  # headers need gloo's (libgloo-dev) and USE_C10D_GLOO.
  find_path(HMR_GLOO_INCLUDE gloo/config.h)
  if(NOT HMR_GLOO_INCLUDE)
    message(FATAL_ERROR "gloo's headers (gloo/config.h) not found: install libgloo-dev (scripts/setup.sh)")
  endif()
  set_source_files_properties(net/src/collective.cpp PROPERTIES COMPILE_DEFINITIONS USE_C10D_GLOO)
endif()
