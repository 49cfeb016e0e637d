#!/usr/bin/env bash
# Runs the whole test suite: core, GUI (under Xvfb) and packaging tests in build/; then the core
# tests again under AddressSanitizer and UndefinedBehaviorSanitizer (build-asan/, GUI and
# benchmarks off); then a short smoke run of every libFuzzer target (build-fuzz/, clang).
# Extra arguments go to the first ctest only (e.g. -L core, -R Motion); with arguments the
# sanitizer and fuzz stages are skipped. The sanitizer and fuzz stages are opt-in for now
# (MONOSCOPE_SANITIZE_TESTS=1, MONOSCOPE_FUZZ_TESTS=1) until their CI minutes are measured.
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

# Under the sanitizers: every core test except the long data runs over MRCLAM dataset 6
# (MclMrclam, SlamMrclam, OdometryCorrectionMrclam, Mrclam.*: minutes each without sanitizers,
# SlamMrclam.Dataset6KnownIdsNoMap 154 s alone, and 2-3 times that with them). The MRCLAM
# reader tests (MrclamReader.*, synthetic folders) stay.
# ASan+UBSan findings abort the test (-fno-sanitize-recover, halt_on_error).
if [ "${MONOSCOPE_SANITIZE_TESTS:-0}" != 0 ]; then
  asan=${MONOSCOPE_ASAN_BUILD_DIR:-build-asan}
  echo "test: sanitizer build in $asan/"
  if cmake -S . -B "$asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMONOSCOPE_SANITIZE=ON \
       -DMONOSCOPE_BUILD_GUI=OFF -DMONOSCOPE_BUILD_BENCH=OFF >/dev/null &&
     cmake --build "$asan" -j"$jobs" >/dev/null; then
    ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=1 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      ctest --test-dir "$asan" --output-on-failure -j"$jobs" -L core \
        -E '^(MclMrclam|SlamMrclam|OdometryCorrectionMrclam|Mrclam)\.' || status=1
  else
    echo "test: the sanitizer build failed"
    status=1
  fi
fi

# libFuzzer smoke: each target a few seconds over its seed corpus (tests/fuzz/README.md).
if [ "${MONOSCOPE_FUZZ_TESTS:-0}" != 0 ]; then
  if command -v clang++-14 >/dev/null; then
    fuzz=${MONOSCOPE_FUZZ_BUILD_DIR:-build-fuzz}
    echo "test: fuzz build in $fuzz/"
    if cmake -S . -B "$fuzz" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMONOSCOPE_FUZZ=ON \
         -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 -DMONOSCOPE_BUILD_GUI=OFF \
         -DMONOSCOPE_BUILD_TESTS=OFF -DMONOSCOPE_BUILD_BENCH=OFF >/dev/null &&
       cmake --build "$fuzz" -j"$jobs" >/dev/null; then
      ctest --test-dir "$fuzz" --output-on-failure -j"$jobs" -L fuzz || status=1
    else
      echo "test: the fuzz build failed"
      status=1
    fi
  else
    echo "test: clang++-14 not installed (scripts/setup.sh installs it): fuzz smoke skipped"
    status=1
  fi
fi
exit $status
