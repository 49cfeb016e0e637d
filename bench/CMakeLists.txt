# Benchmarks (Google Benchmark). Each bench/bench_*.cpp becomes a binary; every benchmark
# measures its peer (OpenCV, scipy, ...) in the same run and reports the ratio, because the
# machine is noisy. Scripts beside them run the non-C++ peers. Not run by ctest.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src IN LISTS bench_sources)
  get_filename_component(n ${src} NAME_WE)
  add_executable(${n} ${src})
  target_link_libraries(${n} PRIVATE monoscope::core benchmark::benchmark)
  target_compile_definitions(${n} PRIVATE
    MONOSCOPE_SHARED_DATA_DIR="${MONOSCOPE_SHARED_DATA_DIR}")
  monoscope_warnings(${n})
endforeach()
