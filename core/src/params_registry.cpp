// The global parameter table: every module's block, in panel order.
// A new module adds its Options::paramModule() here (one line) and nothing else.
#include "monoscope/params.h"

#include "monoscope/dataset.h"
#include "monoscope/estimators.h"
#include "monoscope/evaluation.h"
#include "monoscope/features.h"
#include "monoscope/localization.h"
#include "monoscope/matching.h"
#include "monoscope/motion.h"
#include "monoscope/odometry_correction.h"
#include "monoscope/preview.h"
#include "monoscope/simulator.h"
#include "monoscope/slam.h"

namespace monoscope {

namespace {

#define MONOSCOPE_GENERAL_PARAMS(REAL, INT, BOOL, CHOICE)                                      \
  INT(seed, 42, 0, 2147483647, "",                                                              \
      "Seed of every random generator; the same seed gives the same result, bit for bit")

ParamModule generalModule() {
  return {"general", "General", MONOSCOPE_PARAM_DEFS(MONOSCOPE_GENERAL_PARAMS, "general"), {}};
}

}  // namespace

const ParamTable& ParamTable::global() {
  static const ParamTable table({
      generalModule(),
      MotionOptions::paramModule(),
      PreviewOptions::paramModule(),
      DatasetOptions::paramModule(),
      SimulatorOptions::paramModule(),
      EvaluationOptions::paramModule(),
      FeaturesOptions::paramModule(),
      SurfOptions::paramModule(),
      MatchOptions::paramModule(),
      OdometryCorrectionOptions::paramModule(),
      MclOptions::paramModule(),
      SlamOptions::paramModule(),
      SessionParams::paramModule(),
  });
  return table;
}

}  // namespace monoscope
