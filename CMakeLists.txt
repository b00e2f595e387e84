cmake_minimum_required(VERSION 3.22)
# C is needed by PCL's VTK dependency (it looks for MPI::MPI_C).
project(dul VERSION 0.1.0 DESCRIPTION "DiffusionUavLoc: cross-view UAV localization" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DUL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DUL_BUILD_BENCH "Build the benchmarks in bench/" ON)
# g++'s precompiled header costs every source ~13 s to load (it re-processes LibTorch's
# template instantiations), more than it saves; clang's loads lazily (~2 s) and pays off.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(_dul_pch_default ON)
else()
  set(_dul_pch_default OFF)
endif()
option(DUL_USE_PCH "Precompile the heavy LibTorch headers" ${_dul_pch_default})
# Measured on 2 cores (clang, -O3): the executable's 126 compile jobs took 9 min; in batches of
# 8 about 3 min. Developers editing one file may prefer it off (a batch rebuilds as a whole).
option(DUL_UNITY_BUILD "Compile the sources in unity batches (faster clean builds)" ON)
set(DUL_UNITY_BATCH 8 CACHE STRING "Sources per unity batch")
set(DUL_SANITIZE "" CACHE STRING "Sanitizers to enable, e.g. address;undefined")

include(cmake/compiler.cmake)
include(cmake/dependencies.cmake)
include(cmake/dul_library.cmake)

# One object library per folder; all of them are linked into the shared libdul so that the
# plugins' self-registration (static initializers) always survives linking.
dul_add_folder(core)
file(GLOB_RECURSE DUL_CONFIG_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/configs/*.yaml)
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/generated/embedded_configs.cc
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/generated/embedded_configs.cc
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_configs.cmake
  DEPENDS ${DUL_CONFIG_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_configs.cmake
  COMMENT "Embedding configs/")
target_sources(dul_core PRIVATE ${CMAKE_BINARY_DIR}/generated/embedded_configs.cc ${CMAKE_BINARY_DIR}/generated/version.cc)
# The git revision, refreshed on every build (the script rewrites the file only when it changes).
add_custom_target(dul_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/generated/version.cc
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/version.cc)
add_dependencies(dul_core dul_version)
dul_add_folder(datasets)
dul_add_folder(geometry LIBS pcl_common pcl_sample_consensus SQLite::SQLite3)
# PCL's inlier count bit for bit: no FMA contraction (GCC contracts across statements by default
# where the target has FMA); a file of its own, outside the unity batches and the precompiled header.
set_source_files_properties(geometry/plane_inlier_count.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off
                            SKIP_UNITY_BUILD_INCLUSION ON SKIP_PRECOMPILE_HEADERS ON)
dul_add_folder(priors)
dul_add_folder(modules)
dul_add_folder(losses)
if(DUL_HAVE_FAISS)
  dul_add_folder(retrieval LIBS faiss)
  target_compile_definitions(dul_retrieval PRIVATE DUL_HAVE_FAISS=1)
else()
  dul_add_folder(retrieval)
endif()
dul_add_folder(experiments)
dul_add_folder(apps EXCLUDE torch_main.cc lite_main.cc router_main.cc)
dul_finish_library()

add_executable(dul-torch apps/torch_main.cc)
target_link_libraries(dul-torch PRIVATE libdul)
set_target_properties(dul-torch PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/apps)
include(cmake/front_end.cmake)

if(DUL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DUL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
