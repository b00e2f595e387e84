# Benchmarks: each prints its timings as ratios against a baseline measured in the same run.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(_src IN LISTS _benches)
  get_filename_component(_name ${_src} NAME_WE)
  dul_add_executable(${_name} SOURCES ${_src} ${CMAKE_CURRENT_SOURCE_DIR}/bench_util.cc)
endforeach()
