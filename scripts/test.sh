#!/usr/bin/env bash
# Runs the whole test suite: core, GUI (under Xvfb) and packaging tests in build/; then core
# tests again under AddressSanitizer and UndefinedBehaviorSanitizer and a smoke run of every
# libFuzzer target (build-fuzz/, clang; see below). Extra arguments go to the first ctest only
# (e.g. -L core, -R Motion); with arguments the sanitizer and fuzz stages are skipped.
# Every stage runs; the exit status is non-zero when any failed.
set -uo pipefail
cd "$(dirname "$0")/.."
build=${MONOSCOPE_BUILD_DIR:-build}
jobs=$(nproc)
status=0

# Sweeps through a single-node Slurm (docs/sweeps.md), on the whole suite where Slurm is installed.
if [ $# -eq 0 ] && command -v slurmctld >/dev/null; then
  scripts/slurm-local.sh test "$build" || status=1
fi

xvfb-run -a -s "-screen 0 1280x1024x24" \
  ctest --test-dir "$build" --output-on-failure -j"$jobs" "$@" || status=1
[ $# -eq 0 ] || exit $status

# Sanitizers and fuzz smoke, by default (MONOSCOPE_SANITIZE_TESTS=0 skips both): one clang
# build in build-fuzz/ where everything (core, the CLI, a subset of the core tests, the
# libFuzzer targets) is compiled at -O1 with -fsanitize=fuzzer-no-link,address,undefined, so
# core is built once for both stages. ASan+UBSan findings abort the test or the fuzz run
# (-fno-sanitize-recover, halt_on_error).
# * Core tests under the sanitizers: the binaries in san_tests (readers, calibration,
#   parameters, reliability, assignment, features, the filters on short logs, sessions, CLI),
#   minus the long statistical runs in san_skip (seconds to minutes each without sanitizers,
#   3-5 times that with them; their code paths are those of the short tests kept) and the
#   MRCLAM dataset-6 runs.
# * Fuzz smoke: every target MONOSCOPE_FUZZ_SMOKE_RUNS inputs from its seed corpus, seed 1
#   (tests/fuzz/README.md).
# Measured (CCACHE_DISABLE=1, nice -n 10, -j2, on the shared 2-core machine at a load of ~10;
# CI has 2 free cores and no ccache, so its wall time is about the CPU time / 2): the build of
# core and the 11 fuzz targets 618 CPU s, then the CLI and the 19 test binaries 286 CPU s; the
# 194 core tests about 250 CPU s (189 in a run where the 10 SURF tests aborted at a finding
# since fixed, plus their 79 s rerun); the fuzz smoke 23 CPU s (11 targets x 2000 inputs).
# About 10 min of CI wall time in all (7.5 of them the build). MONOSCOPE_SANITIZE_TESTS=0
# skips the stage.
if [ "${MONOSCOPE_SANITIZE_TESTS:-1}" != 0 ]; then
  if command -v clang++-14 >/dev/null; then
    fuzz=${MONOSCOPE_FUZZ_BUILD_DIR:-build-fuzz}
    san_tests="test_assignment;test_calibration;test_camera;test_cli;test_dataset;test_dataset_mrclam;\
test_evaluation;test_features;test_kitti;test_kitti_raw;test_localization;test_motion;test_params;\
test_parallel;test_reliability;test_rosbag;test_session;test_slam_parts;test_slam_runner;test_sweep"
    san_skip='^((MclMrclam|SlamMrclam|OdometryCorrectionMrclam|Mrclam)\.|SweepCli\.(ParallelTwice|Resumes|AFailedRun)|Assignment\.AgreesWithScipy|MclDeterminism\.SameSeedSameBitsAnyThreadCount)'
    echo "test: sanitizer and fuzz build in $fuzz/"
    if cmake -S . -B "$fuzz" -DMONOSCOPE_FUZZ=ON -DCMAKE_C_COMPILER=clang-14 \
         -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
         "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only -DNDEBUG" \
         -DMONOSCOPE_BUILD_GUI=OFF -DMONOSCOPE_BUILD_BENCH=OFF -DMONOSCOPE_BUILD_TESTS=ON \
         "-DMONOSCOPE_CORE_TESTS=$san_tests" >/dev/null &&
       cmake --build "$fuzz" -j"$jobs" >/dev/null; then
      ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=1 \
      UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
        ctest --test-dir "$fuzz" --output-on-failure -j"$jobs" -L core -E "$san_skip" || status=1
      [ "${MONOSCOPE_FUZZ_TESTS:-1}" = 0 ] ||
        ctest --test-dir "$fuzz" --output-on-failure -j"$jobs" -L fuzz || status=1
    else
      echo "test: the sanitizer and fuzz build failed"
      status=1
    fi
  else
    echo "test: clang++-14 not installed (scripts/setup.sh installs it): sanitizer stage skipped"
    status=1
  fi
fi
exit $status
