include(GoogleTest)

# One test executable per source folder (tests/<folder>/*_test.cc), sharing tests/test_util.
function(dul_folder_tests folder)
  cmake_parse_arguments(ARG "" "TIMEOUT" "LABELS" ${ARGN})
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc)
  if(_srcs)
    file(GLOB _helpers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_fixture.cc)
    dul_add_test(${folder}_tests SOURCES ${_srcs} ${_helpers} ${CMAKE_CURRENT_SOURCE_DIR}/test_util.cc
                 LABELS ${folder} ${ARG_LABELS} TIMEOUT ${ARG_TIMEOUT})
    add_dependencies(${folder}_tests dul)
  endif()
endfunction()

dul_folder_tests(core)
dul_folder_tests(datasets)
dul_folder_tests(geometry TIMEOUT 600)
target_link_libraries(geometry_tests PRIVATE pcl_segmentation)  # the reference RANSAC of plane_inlier_count_test
dul_folder_tests(priors)
dul_folder_tests(modules)
dul_folder_tests(losses)
dul_folder_tests(retrieval)
dul_folder_tests(experiments TIMEOUT 900)
dul_folder_tests(apps)

# The GPU check (scripts/gpu-check.sh): skips on a machine without CUDA; it trains on the tiny
# world, hence the experiments fixture.
dul_add_test(gpu_tests SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/gpu/gpu_check_test.cc
             ${CMAKE_CURRENT_SOURCE_DIR}/experiments/train_fixture.cc ${CMAKE_CURRENT_SOURCE_DIR}/test_util.cc
             LABELS gpu TIMEOUT 600)
add_dependencies(gpu_tests dul)
