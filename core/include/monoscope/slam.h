// Monoscope's SLAM: FastSLAM (a Rao-Blackwellized particle filter) with Davison's depth-
// histogram landmark initialization, on bearing-only logs (MRCLAM; known ids or ids dropped)
// and on camera logs (U-SURF features, descriptor + spatial cost, Hungarian association).
//
//   ParamSet p = ...;                          // slam_* parameters (slam_options.h), seed
//   SlamRunner runner(dataset, p);             // throws Error for a log it cannot run on
//   SlamRunSummary run = runSlam(runner, [](const SlamFrameResult& f) { ...; return RunControl::Continue; });
//   run.best_path, run.map, run.smoothed, run.refined
//
// This header includes the parts:
//   slam_options.h     the parameters and the modes they select (enums)
//   slam_map.h         the persistent copy-on-write map and the shared path tree
//   slam_histogram.h   Davison's depth histogram (both sensors)
//   slam_state.h       the filter's copyable state
//   slam_result.h      per-frame and per-run results
//   slam_filter.h      the filter proper (motion, bearing and camera updates, resampling)
//   slam_runner.h      the log driver (SteppableFilter) and runSlam
// Evaluation (landmark errors, reference landmarks) is in slam_evaluation.h; the end-of-run
// bundle adjustment in slam_refine.h. The model, its modes and the measured figures are
// described in docs/slam.md.
#pragma once

#include "monoscope/slam_filter.h"
#include "monoscope/slam_histogram.h"
#include "monoscope/slam_map.h"
#include "monoscope/slam_options.h"
#include "monoscope/slam_result.h"
#include "monoscope/slam_runner.h"
#include "monoscope/slam_state.h"
