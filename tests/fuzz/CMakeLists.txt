# libFuzzer targets for dul's input parsers, built with clang's AddressSanitizer and
# UndefinedBehaviorSanitizer. A project of its own: it compiles only the parsers' sources (none
# of them needs LibTorch), so it builds in about a minute. scripts/fuzz.sh builds and runs it:
#   scripts/fuzz.sh 30          # every target for 30 s (what CI runs)
#   scripts/fuzz.sh 3600 npy    # one target for an hour
cmake_minimum_required(VERSION 3.22)
project(dul_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): configure with CMAKE_CXX_COMPILER=clang++")
endif()

get_filename_component(DUL_SRC ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)

set(_san -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/generated/embedded_configs.cc
  COMMAND ${CMAKE_COMMAND} -DSRC=${DUL_SRC} -DOUT=${CMAKE_BINARY_DIR}/generated/embedded_configs.cc
          -P ${DUL_SRC}/cmake/embed_configs.cmake
  COMMENT "Embedding configs/")
add_library(dul_parsers STATIC
  ${DUL_SRC}/core/io/atomic_file.cc
  ${DUL_SRC}/core/io/mapped_file.cc
  ${DUL_SRC}/core/io/safetensors.cc
  ${DUL_SRC}/core/formats/npy.cc
  ${DUL_SRC}/core/formats/colmap_model.cc
  ${DUL_SRC}/core/io/image_io.cc
  ${DUL_SRC}/core/io/image_header.cc
  ${DUL_SRC}/core/io/bounded_read.cc
  ${DUL_SRC}/experiments/bundle_manifest.cc
  ${DUL_SRC}/core/config/embedded.cc
  ${DUL_SRC}/core/config/fields.cc
  ${DUL_SRC}/core/config/loader.cc
  ${DUL_SRC}/core/config/node.cc
  ${DUL_SRC}/core/config/yaml_io.cc
  ${CMAKE_BINARY_DIR}/generated/embedded_configs.cc)
target_include_directories(dul_parsers PUBLIC ${DUL_SRC})
target_compile_options(dul_parsers PUBLIC ${_san} -fsanitize=fuzzer-no-link)
target_link_libraries(dul_parsers PUBLIC fmt::fmt yaml-cpp nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_link_options(dul_parsers PUBLIC ${_san})

foreach(target safetensors npy yaml_config colmap_text colmap_binary image image_header bundle_manifest)
  add_executable(fuzz_${target} ${target}_fuzz.cc fuzz_util.cc)
  target_link_libraries(fuzz_${target} PRIVATE dul_parsers)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
