// monoscope-cli localize: Monte Carlo localization of a log in its landmark map.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/localization.h"
#include "monoscope/odometry_correction.h"

namespace monoscope::cli {
namespace {

int runLocalize(const Args& a) {
  ParamSet p = paramsFromArgs(a);
  if (a.has("dataset") == a.has("demo")) throw UsageError("give exactly one of --dataset, --demo");
  if (!a.has("out")) throw UsageError("--out DIR is required");
  const std::unique_ptr<Dataset> owned = openCommandLog(a, &p, true);
  const Dataset& d = *owned;
  const bool global = a.has("global");
  MclLocalizer loc(d, p, global);

  OutputDir out(a.value("out"), a.has("force"));
  installStopHandlers();
  OutputFile tum = openOutput(out / "trajectory.tum");
  OutputFile csv = openOutput(out / "frames.csv");
  tum << "# monoscope localize: " << d.name() << (global ? " (global)" : " (tracking)")
      << "\n# timestamp tx ty tz qx qy qz qw  (yaw about z = theta = beta + pi/2)\n";
  csv << "frame,t,x,y,beta,n_eff,n_eff_ratio,particles,resampled,injected,observations,pairs,"
         "error_m,predict_ms,associate_ms,update_ms,resample_ms,total_ms,extract_ms\n";
  const std::size_t n = d.size();
  double se = 0.0;
  long ne = 0, pairs = 0, correct = 0;
  std::size_t lastPct = 101;
  OdometryCorrectionRun odo;
  double lastT = std::nan("");
  // A stop signal ends the run at a frame boundary; the outputs hold the frames done.
  const MclRunSummary run = runLocalization(loc, [&](const MclFrameResult& r) {
    lastT = r.t;
    if (r.odometry_correction.enabled) {
      odo.t.push_back(r.t);
      odo.results.push_back(r.odometry_correction);
    }
    const Pose2& m = r.estimate.mean;
    const double th = thetaFromBeta(m.beta);
    tum << LogTime{r.t} << ' ' << m.x << ' ' << m.y << " 0 0 0 " << std::sin(th / 2) << ' '
        << std::cos(th / 2) << '\n';
    double e = std::nan("");
    if (r.ground_truth) {
      e = std::hypot(m.x - r.ground_truth->x, m.y - r.ground_truth->y);
      se += e * e;
      ++ne;
    }
    for (const auto& q : r.pairs) {
      ++pairs;
      if (q.landmark_id == q.true_landmark_id) ++correct;
    }
    csv << r.frame << ',' << LogTime{r.t} << ',' << m.x << ',' << m.y << ',' << m.beta << ','
        << r.n_eff << ',' << r.n_eff_ratio << ',' << r.particle_count << ','
        << (r.resampled ? 1 : 0) << ',' << r.injected << ',' << r.observations << ',' << r.pairs.size() << ',' << e << ','
        << r.timing.predict_ms << ',' << r.timing.associate_ms << ',' << r.timing.update_ms << ','
        << r.timing.resample_ms << ',' << r.timing.total_ms << ',' << r.timing.extract_ms << '\n';
    const std::size_t pct = (r.frame + 1) * 100 / n;
    if (pct != lastPct && pct % 5 == 0) {
      std::cerr << "\rlocalize: " << pct << "% (" << r.frame + 1 << "/" << n << " frames)";
      lastPct = pct;
    }
    return stopSignal() ? RunControl::Stop : RunControl::Continue;
  });
  const std::size_t done = run.frames;
  std::cerr << "\n";
  tum.commit();
  csv.commit();
  p.save((out / "params.json").string());
  if (!odo.t.empty()) writeOdometryCorrectionCsv((out / "odometry_correction.csv").string(), odo);
  RunSummary sum;
  if (ne) {
    sum.printf("frames %zu  position RMSE %.4f m", done, std::sqrt(se / double(ne)));
    if (pairs)
      sum.printf(
                   loc.cameraMode()
                       ? "  associations %ld, within 3 px of the truth's projection %.4f"
                       : "  associations %ld, matching the log's ids %.4f",
                   pairs, double(correct) / double(pairs));
    sum.printf("\n");
  } else {
    sum.printf("frames %zu (no ground truth)\n", done);
  }
  if (d.info().odometry_synthetic)  // say it wherever the figures go (params.json has the flag)
    sum.printf("odometry: %s\n", d.info().odometry_source.c_str());
  return finishRun(out, sum, done, n, lastT);
}

Command makeCommand() {
  Command c;
  c.name = "localize";
  c.summary = "Monte Carlo localization of a log in its landmark map";
  c.usage =
      "monoscope-cli localize --dataset PATH|--demo [--global] [--robot N] [--params FILE] "
      "[--set name=value ...] --out DIR [--force]";
  c.details =
      "Runs the particle filter (parameters mcl_*, the motion alphas and seed; see\n"
      "'monoscope-cli params') over every frame of the log, from the first ground-truth pose\n"
      "(tracking) or, with --global, from particles spread over the map. Writes into DIR:\n"
      "  trajectory.tum  the estimate per frame (TUM: t x y z qx qy qz qw, yaw = beta + pi/2)\n"
      "  frames.csv      N_eff, particle count, observations (camera: features), pairs, error\n"
      "                  and timing per frame (extract_ms: camera logs' feature extraction)\n"
      "  odometry_correction.csv  with --set odometry_correction=on: the turn scale, drift and\n"
      "                  objective per frame (docs/odometry.md)\n"
      "  params.json     the parameters used\n"
      "  summary.txt     'complete: N frames' or 'partial: stopped by SIGINT after frame K of N\n"
      "                  (t = T s)', then the summary printed on stdout\n"
      "DIR must be new or empty, or hold an earlier run, which --force replaces. SIGINT or\n"
      "SIGTERM stops the run after the current frame: every file is written for the frames done\n"
      "and the exit status is 130 (SIGINT) or 143 (SIGTERM); a second signal stops at once.\n"
      "Prints the position RMSE when the log has ground truth. Progress goes to stderr.\n"
      "MRCLAM: --dataset .../MRCLAM_Dataset6 --robot N; the tuned parameters are in\n"
      "eval/mcl_mrclam.json (docs/localization.md).\n"
      "Camera logs (no bearings; a map with SURF descriptors, e.g. 'simulate --set\n"
      "sim_surf_map=true --set sim_bearings=false'): SURF per frame, matched to the map by\n"
      "match_* (descriptor + spatial cost, Hungarian), pixel update (mcl_pixel_sigma).";
  c.options = {{"dataset", 1, false, "PATH", "log to read (native, MRCLAM, ...)"},
               {"demo", 0, false, "", "use the built-in synthetic bearing-only log"},
               {"global", 0, false, "", "start unknown: global localization"},
               {"robot", 1, false, "N", "MRCLAM robot 1..5 (sets data_robot)"},
               {"out", 1, false, "DIR", "output folder (created)"},
               forceOption()};
  for (auto& o : paramOptions()) c.options.push_back(o);
  c.run = runLocalize;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
