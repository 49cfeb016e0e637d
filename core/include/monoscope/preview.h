// Monoscope: the motion-model preview, used when tuning the motion noise.
//
//   MotionPreview m = sampleMotionPreview(params);   // preview_* and the motion parameters
//
// A cloud of poses sampled from the current motion model for one odometry step taken from the
// origin (0, 0, beta = 0, facing +y). The GUI's motion-preview view draws it; the CLI's
// `motion` command prints the same kind of samples.
#pragma once

#include <vector>

#include "monoscope/geometry.h"
#include "monoscope/motion.h"
#include "monoscope/params.h"

#define MONOSCOPE_PREVIEW_PARAMS(REAL, INT, BOOL, CHOICE)                                     \
  INT(preview_samples, 500, 1, 100000, "", "Motion preview: number of sampled poses")          \
  REAL(preview_forward, 1.0, -10.0, 10.0, "m", "Motion preview: forward odometry step")        \
  REAL(preview_side, 0.0, -10.0, 10.0, "m", "Motion preview: sideward odometry step")          \
  REAL(preview_rot, 0.5, -3.14159265358979, 3.14159265358979, "rad",                           \
       "Motion preview: odometry rotation")

namespace monoscope {

struct PreviewOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_PREVIEW_PARAMS)

  static ParamModule paramModule();
  static PreviewOptions fromParams(const ParamSet& p);
};

struct MotionPreview {
  std::string model;          // "fsr" or "rfr"
  Pose2 start;                // always the origin
  Pose2 expected;             // the noise-free end pose
  std::vector<Pose2> samples;
};

// Samples the preview cloud for the given parameters; seeded from p's `seed`, so the same
// parameters always give the same cloud.
MotionPreview sampleMotionPreview(const ParamSet& p);

}  // namespace monoscope
