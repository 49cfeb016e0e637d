// monoscope-cli eval: ATE (unaligned and SE(2)-aligned) and RPE per metre of an estimated
// trajectory against ground truth.
#include <cmath>
#include <cstdio>
#include <string>
#include <filesystem>

#include "cli.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/evaluation.h"

namespace monoscope::cli {
namespace {

bool isDataset(const std::string& spec) {
  const std::string f = detectDatasetFormat(spec);
  return !f.empty() && f != "carmen";  // a plain file is a trajectory file, not a CARMEN log
}

std::vector<TimedPose> loadTrajectory(const std::string& spec, bool groundTruth, const ParamSet& p) {
  if (isDataset(spec)) {
    const auto d = openDataset(spec, DatasetOptions::fromParams(p));
    if (!groundTruth) return d->odometryTrack();
    auto gt = d->groundTruthTrack();
    if (gt.empty()) gt = d->groundTruthAtFrames();
    if (gt.empty()) throw Error(spec + ": the dataset has no ground truth");
    return gt;
  }
  return readTrajectory(spec);
}

void printStats(const char* name, const ErrorStats& s, const char* unit) {
  std::printf("%-22s rmse %9.4f  mean %9.4f  median %9.4f  max %9.4f  %s\n", name, s.rmse, s.mean,
              s.median, s.max, unit);
}

// A JSON number: %.9g, or null where the value is not finite (JSON has no inf or nan; e.g. the
// errors of an evaluation that paired no poses).
std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

void jsonStats(const char* name, const ErrorStats& s, bool comma) {
  std::printf("  \"%s\": {\"rmse\": %s, \"mean\": %s, \"median\": %s, \"max\": %s}%s\n", name,
              num(s.rmse).c_str(), num(s.mean).c_str(), num(s.median).c_str(), num(s.max).c_str(),
              comma ? "," : "");
}

int runEval(const Args& a) {
  const ParamSet p = paramsFromArgs(a);
  const EvaluationOptions o = EvaluationOptions::fromParams(p);
  const std::string gtSpec = a.value("gt"), estSpec = a.value("est");
  const auto gt = loadTrajectory(gtSpec, true, p);
  const auto est = loadTrajectory(estSpec, false, p);
  const EvaluationResult r = evaluateTrajectory(gt, est, o);
  if (a.has("tum-out")) writeTumTrajectory(a.value("tum-out"), est);
  if (a.has("kitti-out")) writeKittiTrajectory(a.value("kitti-out"), est);
  if (a.has("gt-tum-out")) writeTumTrajectory(a.value("gt-tum-out"), gt);
  if (a.has("json")) {
    std::printf("{\n  \"gt_poses\": %zu, \"est_poses\": %zu, \"matched\": %zu, \"gt_length_m\": %s,\n",
                r.gt_poses, r.est_poses, r.matched, num(r.gt_length_m).c_str());
    jsonStats("ate_m", r.ate_m, true);
    jsonStats("ate_aligned_m", r.ate_aligned_m, true);
    jsonStats("heading_rad", r.heading_rad, true);
    jsonStats("heading_aligned_rad", r.heading_aligned_rad, true);
    std::printf("  \"align_rotation_rad\": %s, \"align_translation_m\": [%s, %s],\n",
                num(r.align_rotation_rad).c_str(), num(r.align_translation_m.x()).c_str(),
                num(r.align_translation_m.y()).c_str());
    std::printf("  \"rpe_delta_m\": %s, \"rpe_segments\": %zu,\n", num(r.rpe_delta_m).c_str(),
                r.rpe_segments);
    jsonStats("rpe_trans_m_per_m", r.rpe_trans_m_per_m, true);
    jsonStats("rpe_rot_rad_per_m", r.rpe_rot_rad_per_m, false);
    std::printf("}\n");
    return 0;
  }
  std::printf("paired %zu of %zu estimated poses with the ground truth (%zu poses); ground-truth "
              "path %.2f m\n",
              r.matched, r.est_poses, r.gt_poses, r.gt_length_m);
  printStats("ATE unaligned", r.ate_m, "m");
  printStats("ATE aligned (SE(2))", r.ate_aligned_m, "m");
  printStats("heading unaligned", r.heading_rad, "rad");
  printStats("heading aligned", r.heading_aligned_rad, "rad");
  std::printf("alignment est->gt: rotation %.5f rad, translation (%.4f, %.4f) m\n",
              r.align_rotation_rad, r.align_translation_m.x(), r.align_translation_m.y());
  char name[64];
  std::snprintf(name, sizeof name, "RPE trans per %.3g m", r.rpe_delta_m);
  printStats(name, r.rpe_trans_m_per_m, "m/m");
  std::snprintf(name, sizeof name, "RPE rot per %.3g m", r.rpe_delta_m);
  printStats(name, r.rpe_rot_rad_per_m, "rad/m");
  std::printf("(%zu RPE segments)\n", r.rpe_segments);
  return 0;
}

Command makeCommand() {
  Command c;
  c.name = "eval";
  c.summary = "trajectory errors: ATE (unaligned, SE(2)-aligned) and RPE per metre";
  c.usage = "monoscope-cli eval --gt FILE|LOG --est FILE|LOG [--json] [--tum-out FILE] [--kitti-out FILE]";
  c.details =
      "Trajectory files: TUM 't x y z qx qy qz qw', native 't x y beta', or KITTI (12 numbers;\n"
      "the line index is the time). A log folder (or MRCLAM 'PATH#robotN') as --gt gives its\n"
      "ground truth, as --est its odometry (the dead-reckoning baseline). Every estimated pose is\n"
      "paired with the ground truth at its time (interpolated; eval_* parameters). --tum-out and\n"
      "--kitti-out write the estimate in those formats (for evo), --gt-tum-out the ground truth.\n"
      "--json prints null for a figure that is not a finite number (e.g. no segment for RPE).";
  c.options = {{"gt", 1, false, "FILE|LOG", "ground truth (required)"},
               {"est", 1, false, "FILE|LOG", "estimate (required)"},
               {"json", 0, false, "", "print the result as JSON"},
               {"tum-out", 1, false, "FILE", "write the estimate as a TUM trajectory"},
               {"kitti-out", 1, false, "FILE", "write the estimate as a KITTI trajectory"},
               {"gt-tum-out", 1, false, "FILE", "write the ground truth as a TUM trajectory"}};
  for (auto& o : paramOptions()) c.options.push_back(o);
  c.run = runEval;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
