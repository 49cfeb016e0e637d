// monoscope-cli odometry: the online odometry correction alone over a bearing log, compared
// with the error model fitted to the ground truth (docs/odometry.md).
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/localization.h"
#include "monoscope/odometry_correction.h"

namespace monoscope::cli {
namespace {

int runOdometry(const Args& a) {
  ParamSet p = paramsFromArgs(a);
  const std::unique_ptr<Dataset> d = openCommandLog(a, &p, false);
  const MclOptions mcl = MclOptions::fromParams(p);
  const double delay = mcl.mcl_odom_delay_s;
  const double fitWindow = a.has("fit-window") ? a.number("fit-window") : 2.0;
  if (!(fitWindow > 0.0)) throw UsageError("--fit-window must be > 0 s");
  OdometryCorrectionOptions o = OdometryCorrectionOptions::fromParams(p);
  o.odometry_correction = true;
  const OdometryCorrectionRun run = runOdometryCorrection(*d, o, delay, mcl.mcl_odom_scale_for);
  if (a.has("out")) {
    OutputDir out(a.value("out"), a.has("force"));
    writeOdometryCorrectionCsv((out / "odometry_correction.csv").string(), run);
    p.save((out / "params.json").string());
    out.finish("complete");
  }
  const OdometryCorrectionResult& last = run.results.back();
  std::fprintf(stdout, "online turn_scale %.5f drift_rad_per_m %.6f", last.turn_scale,
               last.drift_rad_per_m);
  if (!d->groundTruthTrack().empty()) {
    const OdometryFit f = fitOdometryToGroundTruth(*d, delay, fitWindow, true);
    const OdometryFit f0 = fitOdometryToGroundTruth(*d, delay, fitWindow, false);
    std::fprintf(stdout,
                 "  fit turn_scale %.5f drift_rad_per_m %.6f (%d windows, rms %.4f rad)"
                 "  fit turn_scale alone %.5f  online/fit %.4f",
                 f.model.turn_scale, f.model.drift_rad_per_m, f.windows, f.rms_rad,
                 f0.model.turn_scale, last.turn_scale / f.model.turn_scale);
  }
  std::fprintf(stdout, "\n");
  return std::fflush(stdout) == 0 ? 0 : 1;
}

Command makeCommand() {
  Command c;
  c.name = "odometry";
  c.summary = "estimate the odometry's turn scale and drift from the bearings alone";
  c.usage =
      "monoscope-cli odometry --dataset PATH [--robot N] [--fit-window S] [--params FILE] "
      "[--set name=value ...] [--out DIR [--force]]";
  c.details =
      "Runs the online odometry correction (odometry_* parameters; docs/odometry.md) over the\n"
      "log's odometry and bearing observations, without a filter, the odometry read\n"
      "mcl_odom_delay_s late; without the map, or with odometry_mode=map with the log's map\n"
      "(the window's pose given once, from the first frame's ground truth, and carried on).\n"
      "Prints the final estimate and, when the log has\n"
      "ground truth, the turn scale and drift fitted to it (least squares of the odometry's\n"
      "heading change against the true heading change and path length over consecutive windows\n"
      "of --fit-window seconds, default 2) and the ratio online / fit. With --out DIR, writes\n"
      "odometry_correction.csv (per frame) and params.json.";
  c.options = {{"dataset", 1, false, "PATH", "log to read (native, MRCLAM, ...)"},
               {"robot", 1, false, "N", "MRCLAM robot 1..5 (sets data_robot)"},
               {"fit-window", 1, false, "S", "window of the ground-truth fit (s, default 2)"},
               {"out", 1, false, "DIR", "output folder (created; new, empty or an earlier run)"},
               forceOption()};
  for (auto& o : paramOptions()) c.options.push_back(o);
  c.run = runOdometry;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
