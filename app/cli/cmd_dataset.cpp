// monoscope-cli dataset: what a log holds; conversion to the native format and to trajectories.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cli.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/evaluation.h"
#include "monoscope/simulator.h"

namespace monoscope::cli {
namespace {

int runDataset(const Args& a) {
  const ParamSet p = paramsFromArgs(a);
  std::string spec;
  if (a.has("demo")) {
    if (!a.positionals().empty()) throw UsageError("--demo and a PATH exclude each other");
    spec = ensureDemoLog(p, [](std::size_t d, std::size_t n) {
      if (d == n || d % 25 == 0) std::fprintf(stderr, "\rdemo log: frame %zu/%zu%s", d, n, d == n ? "\n" : "");
      return true;
    });
  } else {
    if (a.positionals().empty()) throw UsageError("missing PATH (or --demo)");
    spec = a.positionals()[0];
  }
  const auto d = openDataset(spec, DatasetOptions::fromParams(p));
  const DatasetInfo& in = d->info();
  std::printf("path        %s\nname        %s\nformat      %s\nunits       %s\nframes      %zu\n",
              spec.c_str(), in.name.c_str(), in.format.c_str(), in.units.c_str(), d->size());
  if (!d->empty())
    std::printf("time        %.3f .. %.3f s (%.1f s)\n", d->frame(0).t, d->frame(d->size() - 1).t,
                d->frame(d->size() - 1).t - d->frame(0).t);
  std::size_t images = 0, bearings = 0, gt = 0;
  double odoLen = 0;
  for (std::size_t k = 0; k < d->size(); ++k) {
    const Frame& f = d->frame(k);
    images += f.hasImage() ? 1 : 0;
    bearings += f.bearings.size();
    gt += f.ground_truth ? 1 : 0;
    if (k) odoLen += std::hypot(f.odometry.x - d->frame(k - 1).odometry.x, f.odometry.y - d->frame(k - 1).odometry.y);
  }
  std::printf("images      %zu\nbearings    %zu\nground truth %zu frames, %zu track poses\n", images,
              bearings, gt, d->groundTruthTrack().size());
  std::printf("odometry    %.2f m travelled, %s\n", odoLen, in.odometry_source.c_str());
  if (d->camera()) {
    const auto& c = *d->camera();
    std::printf("camera      %dx%d fx %.2f fy %.2f cx %.2f cy %.2f k1 %.4g k2 %.4g p1 %.4g p2 %.4g k3 %.4g\n",
                c.width, c.height, c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.k3);
  }
  const auto& m = d->mount();
  std::printf("mount       height %.3f m pitch %.4f rad yaw %.4f rad forward %.3f m\n", m.height_m,
              m.pitch_rad, m.yaw_rad, m.forward_m);
  if (d->bearingSensor())
    std::printf("bearing     field of view +-%.3f rad\n", d->bearingSensor()->fov_half_rad);
  if (d->landmarks())
    std::printf("landmarks   %zu%s\n", d->landmarks()->size(),
                d->landmarks()->descriptor_type.empty() ? "" : (" (" + d->landmarks()->descriptor_type + ")").c_str());
  for (const std::string& line : in.contents) std::printf("%s\n", line.c_str());
  std::printf("warnings    %zu\n", d->warnings().size());
  const std::size_t show = a.has("all-warnings") ? d->warnings().size() : std::min<std::size_t>(10, d->warnings().size());
  for (std::size_t i = 0; i < show; ++i) std::printf("  %s\n", d->warnings()[i].c_str());
  if (show < d->warnings().size()) std::printf("  ... (--all-warnings)\n");
  if (gt > 1) {
    std::vector<TimedPose> g = d->groundTruthTrack();
    if (g.empty()) g = d->groundTruthAtFrames();
    const EvaluationResult r = evaluateTrajectory(g, d->odometryTrack(), EvaluationOptions::fromParams(p));
    std::printf("dead reckoning vs ground truth: ATE %.3f m (aligned %.3f m), RPE %.4f m/m\n",
                r.ate_m.rmse, r.ate_aligned_m.rmse, r.rpe_trans_m_per_m.rmse);
  }
  if (a.has("export-native")) {
    writeNativeLog(*d, a.value("export-native"));
    std::fprintf(stderr, "dataset: wrote %s\n", a.value("export-native").c_str());
  }
  if (a.has("odometry-tum")) writeTumTrajectory(a.value("odometry-tum"), d->odometryTrack());
  if (a.has("groundtruth-tum")) {
    std::vector<TimedPose> g = d->groundTruthTrack();
    if (g.empty()) g = d->groundTruthAtFrames();
    writeTumTrajectory(a.value("groundtruth-tum"), g);
  }
  return 0;
}

Command makeCommand() {
  Command c;
  c.name = "dataset";
  c.summary = "describe a log (native, MRCLAM PATH#robotN, TUM RGB-D, KITTI, ROS bag, CARMEN); convert it";
  c.usage = "monoscope-cli dataset PATH|--demo [--export-native DIR] [--odometry-tum FILE] [--groundtruth-tum FILE]";
  c.details =
      "Prints what the log holds and, with ground truth, the dead-reckoning error of its\n"
      "odometry. --export-native writes it as a native log (docs/log-format.md); the TUM\n"
      "options write its odometry or ground truth as TUM trajectories. --demo uses the demo\n"
      "log (generated once into the cache). data_* parameters control the readers; a ROS\n"
      "bag's topics are listed with their numbers for data_bag_*_topic.";
  c.options = {{"demo", 0, false, "", "the demo log"},
               {"export-native", 1, false, "DIR", "write the log in the native format"},
               {"odometry-tum", 1, false, "FILE", "write the odometry as a TUM trajectory"},
               {"groundtruth-tum", 1, false, "FILE", "write the ground truth as a TUM trajectory"},
               {"all-warnings", 0, false, "", "print every warning"}};
  for (auto& o : paramOptions()) c.options.push_back(o);
  c.minPositionals = 0;
  c.maxPositionals = 1;
  c.run = runDataset;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
