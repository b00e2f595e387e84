# dul_add_folder(NAME [EXCLUDE file...] [LIBS lib...]): one OBJECT library per source folder,
# from every .cc under NAME/ (so a new plugin is one new file, no CMake edit).
# dul_finish_library(): links all folder objects into the shared library `libdul`.

set(DUL_FOLDERS "" CACHE INTERNAL "")
set(DUL_COMMON_LIBS torch ${OpenCV_LIBS} Eigen3::Eigen yaml-cpp fmt::fmt spdlog::spdlog
    nlohmann_json::nlohmann_json Threads::Threads)

function(dul_add_folder name)
  cmake_parse_arguments(ARG "" "" "EXCLUDE;LIBS" ${ARGN})
  file(GLOB_RECURSE _srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${name}/*.cc)
  foreach(_ex IN LISTS ARG_EXCLUDE)
    list(REMOVE_ITEM _srcs ${CMAKE_SOURCE_DIR}/${name}/${_ex})
  endforeach()
  if(NOT _srcs)
    return()  # a folder without sources yet (the glob re-runs when one appears)
  endif()
  set(_target dul_${name})
  add_library(${_target} OBJECT ${_srcs})
  target_include_directories(${_target} PUBLIC ${CMAKE_SOURCE_DIR})
  target_link_libraries(${_target} PUBLIC ${DUL_COMMON_LIBS} ${ARG_LIBS})
  target_compile_options(${_target} PRIVATE ${DUL_WARNINGS})
  dul_use_pch(${_target})
  dul_use_unity(${_target})
  set(DUL_FOLDERS ${DUL_FOLDERS} ${name} CACHE INTERNAL "")
  set_property(GLOBAL APPEND PROPERTY DUL_FOLDER_LIBS ${ARG_LIBS})
endfunction()

# The first target builds the precompiled header; the others reuse it (same flags).
function(dul_use_pch target)
  if(NOT DUL_USE_PCH)
    return()
  endif()
  if(NOT TARGET dul_pch)
    add_library(dul_pch OBJECT ${CMAKE_SOURCE_DIR}/cmake/pch.cc)
    target_link_libraries(dul_pch PUBLIC ${DUL_COMMON_LIBS})
    target_compile_options(dul_pch PRIVATE ${DUL_WARNINGS})
    target_precompile_headers(dul_pch PRIVATE ${CMAKE_SOURCE_DIR}/cmake/pch.h)
  endif()
  target_precompile_headers(${target} REUSE_FROM dul_pch)
endfunction()

# Unity batches: each source's compile is mostly LibTorch's templates, instantiated and
# optimised again in every file; batching DUL_UNITY_BATCH sources shares that work. Sources keep
# their helpers' names apart for it (shared ones live in headers such as core/runtime/stopwatch.h).
function(dul_use_unity target)
  if(DUL_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${DUL_UNITY_BATCH})
  endif()
endfunction()

function(dul_finish_library)
  set(_objs "")
  foreach(_f IN LISTS DUL_FOLDERS)
    list(APPEND _objs $<TARGET_OBJECTS:dul_${_f}>)
  endforeach()
  get_property(_extra GLOBAL PROPERTY DUL_FOLDER_LIBS)
  add_library(libdul SHARED ${_objs})
  set_target_properties(libdul PROPERTIES OUTPUT_NAME dul)
  target_include_directories(libdul PUBLIC ${CMAKE_SOURCE_DIR})
  target_link_libraries(libdul PUBLIC ${DUL_COMMON_LIBS} ${_extra})
endfunction()

# dul_add_executable(NAME SOURCES... [LIBS lib...]): the sources compile as a PIC object library
# so they can reuse the precompiled header (an executable's -fPIE would not match it).
function(dul_add_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;DEFINITIONS" ${ARGN})
  add_library(${name}_obj OBJECT ${ARG_SOURCES})
  target_link_libraries(${name}_obj PUBLIC libdul ${ARG_LIBS})
  target_compile_options(${name}_obj PRIVATE ${DUL_WARNINGS})
  target_compile_definitions(${name}_obj PRIVATE ${ARG_DEFINITIONS})
  dul_use_pch(${name}_obj)
  dul_use_unity(${name}_obj)
  add_executable(${name} $<TARGET_OBJECTS:${name}_obj>)
  target_link_libraries(${name} PRIVATE libdul ${ARG_LIBS})
endfunction()

# dul_add_test(NAME SOURCES... [LABELS l...] [TIMEOUT s]): one GoogleTest executable, its tests
# discovered when ctest runs (not at build time, which would run every binary on each build).
function(dul_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LABELS" ${ARGN})
  dul_add_executable(${name} SOURCES ${ARG_SOURCES} LIBS GTest::gtest GTest::gtest_main
      DEFINITIONS DUL_SOURCE_DIR="${CMAKE_SOURCE_DIR}" DUL_BINARY_DIR="${CMAKE_BINARY_DIR}"
                  DUL_EXE="$<TARGET_FILE:dul>")
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
      PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
      ENVIRONMENT "DUL_TEST_TMP=${CMAKE_BINARY_DIR}/test-tmp")
endfunction()
