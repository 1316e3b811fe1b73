cmake_minimum_required(VERSION 3.25)
# C is needed by VTK's MPI target once the studio links VTK.
project(lidar_hmr_studio VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(HMR_WERROR "Treat compiler warnings in project code as errors" ON)
option(HMR_BUILD_TESTS "Build unit tests" ON)
option(HMR_BUILD_BENCHMARKS "Build Google Benchmark programs" ON)
option(HMR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HMR_FUZZ "Build the libFuzzer harnesses (clang; use the fuzz preset)" OFF)
# The learned engine (libtorch). Off in the sanitizer and fuzz builds: Debian's libtorch is not
# instrumented, and its tests would dominate a sanitizer run.
option(HMR_BUILD_NET "Build the learned engine (engine/net, hmr train; libtorch)" ON)
# The CC0 MakeHuman assets live beside the checkout (../shared/makehuman); a clone elsewhere
# finds them through $HMR_MAKEHUMAN_DIR.
set(HMR_MAKEHUMAN_DEFAULT "${CMAKE_SOURCE_DIR}/../shared/makehuman")
foreach(candidate "$ENV{HMR_MAKEHUMAN_DIR}" "${CMAKE_SOURCE_DIR}/../shared/makehuman")
  if(candidate AND EXISTS "${candidate}/3dobjs/base.obj")
    set(HMR_MAKEHUMAN_DEFAULT "${candidate}")
    break()
  endif()
endforeach()
set(HMR_MAKEHUMAN_DIR "${HMR_MAKEHUMAN_DEFAULT}"
    CACHE PATH "Folder of the CC0 MakeHuman assets the default body model is built from")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # Paths relative to the checkout, so that every clone (CI's fresh ones too) shares the cache.
  set(HMR_CCACHE ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} CCACHE_NOHASHDIR=1
      ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${HMR_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${HMR_CCACHE})
endif()

# Warnings for our own code only (third-party headers are included as SYSTEM).
add_library(hmr_warnings INTERFACE)
target_compile_options(hmr_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual)
if(HMR_WERROR)
  target_compile_options(hmr_warnings INTERFACE -Werror)
endif()
if(HMR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(HMR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HMR_FUZZ needs clang (libFuzzer): use the fuzz preset")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Large allocations through glibc malloc are 10-50x slower on this kind of machine (page
# faults); executables link tcmalloc (not with sanitizers, which bring their own allocator).
add_library(hmr_malloc INTERFACE)
if(NOT HMR_SANITIZE)
  find_library(TCMALLOC_LIBRARY NAMES tcmalloc_minimal libtcmalloc_minimal.so.4)
  if(TCMALLOC_LIBRARY)
    target_link_libraries(hmr_malloc INTERFACE ${TCMALLOC_LIBRARY})
  else()
    message(WARNING "tcmalloc not found (libgoogle-perftools-dev): large allocations will be slow")
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
# Debian's libzip CMake config requires the zip tools binaries; pkg-config does not.
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(ZLIB REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(engine)
add_subdirectory(plugins)  # readers; defines hmr_plugins
add_subdirectory(resources)  # defines HMR_DEFAULT_MODEL_PATH for the app
add_subdirectory(widgets)  # the scene layer (VTK, no Qt); sets HMR_HAVE_WIDGETS
add_subdirectory(app)

if(HMR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(HMR_BUILD_TESTS OR HMR_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
