#!/usr/bin/env bash
# Runs the whole test suite: core, GUI (under Xvfb) and packaging tests. Extra arguments go to
# ctest (e.g. -L core, -R Motion).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${MONOSCOPE_BUILD_DIR:-build}
# Sweeps through a single-node Slurm (docs/sweeps.md), on the whole suite where Slurm is installed.
if [ $# -eq 0 ] && command -v slurmctld >/dev/null; then scripts/slurm-local.sh test "$build"; fi
exec xvfb-run -a -s "-screen 0 1280x1024x24" \
  ctest --test-dir "$build" --output-on-failure -j"$(nproc)" "$@"
