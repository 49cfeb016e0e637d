# libFuzzer targets, one per parser (README.md). Built with -DMONOSCOPE_FUZZ=ON and clang
# (Debian's clang-14 and libclang-rt-14-dev): the whole tree is then compiled with
# -fsanitize=fuzzer-no-link,address,undefined, and each target links libFuzzer's main.
# ctest -L fuzz (the smoke run of scripts/test.sh) runs each target over its seed corpus in
# corpus/<target>/ and then MONOSCOPE_FUZZ_SMOKE_RUNS mutated inputs, libFuzzer seed 1, so a
# smoke failure repeats with the same command (new inputs go to a scratch folder in the build
# tree, never to the repo); MONOSCOPE_FUZZ_SMOKE_SECONDS caps each run on a slow machine.
set(MONOSCOPE_FUZZ_SMOKE_RUNS 2000 CACHE STRING "Inputs each fuzz target runs under ctest -L fuzz")
set(MONOSCOPE_FUZZ_SMOKE_SECONDS 60 CACHE STRING "Longest a fuzz target runs under ctest -L fuzz")
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src IN LISTS fuzz_sources)
  get_filename_component(n ${src} NAME_WE)
  add_executable(${n} ${src})
  target_link_libraries(${n} PRIVATE monoscope::core)
  target_link_options(${n} PRIVATE -fsanitize=fuzzer)
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${n})
  set(scratch ${CMAKE_CURRENT_BINARY_DIR}/scratch/${n})
  add_test(NAME fuzz.${n}
    COMMAND sh -c "mkdir -p \"$2\" && exec \"$1\" -runs=$5 -seed=1 -max_total_time=$3 -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \"$2\" \"$4\""
            sh $<TARGET_FILE:${n}> ${scratch} ${MONOSCOPE_FUZZ_SMOKE_SECONDS} ${corpus}
            ${MONOSCOPE_FUZZ_SMOKE_RUNS})
  set_tests_properties(fuzz.${n} PROPERTIES LABELS fuzz TIMEOUT 600)
endforeach()
# `cmake --build B --target fuzz_targets` builds the targets and core only (not the CLI).
list(TRANSFORM fuzz_sources REPLACE ".*/(fuzz_[^/]*)\\.cpp$" "\\1" OUTPUT_VARIABLE fuzz_names)
add_custom_target(fuzz_targets DEPENDS ${fuzz_names})
