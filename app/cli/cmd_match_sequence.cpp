// monoscope-cli match-sequence: frame-to-frame matching on a real image sequence, every matcher
// scored against the epipolar truth of the ground-truth relative pose (sequence_matching.h).
#include <cstdio>
#include <iostream>

#include "cli.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/sequence_matching.h"

namespace monoscope::cli {
namespace {

std::string jsonString(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      o += buf;
      continue;
    }
    o += c;
  }
  return o + "\"";
}

int runMatchSequence(const Args& a) {
  ParamSet p = paramsFromArgs(a);
  const std::unique_ptr<Dataset> d = openCommandLog(a, &p, false);
  SequenceMatchOptions o;
  o.seed = p.seed();
  if (a.has("extractor")) o.extractor = a.value("extractor");
  if (a.has("features")) o.max_features = static_cast<int>(a.integer("features"));
  if (a.has("min-depth")) o.min_depth_m = a.number("min-depth");
  if (a.has("max-depth")) o.max_depth_m = a.number("max-depth");
  if (a.has("depths")) o.depth_hypotheses = static_cast<int>(a.integer("depths"));
  if (a.has("pose-samples")) o.pose_samples = static_cast<int>(a.integer("pose-samples"));
  if (a.has("meas-sigma")) o.meas_sigma_px = a.number("meas-sigma");
  if (a.has("threshold")) o.sampson_threshold_px = a.number("threshold");
  if (a.has("pairs")) o.max_pairs = static_cast<int>(a.integer("pairs"));
  std::string why;
  if (!o.IsValid(&why)) throw UsageError(why);
  const SequenceMatchSummary s = evaluateSequenceMatching(*d, p, o, [](std::size_t k, std::size_t n) {
    std::fprintf(stderr, "\rmatch-sequence: pair %zu/%zu%s", k, n, k == n ? "\n" : "");
    return true;
  });
  const DatasetInfo& in = d->info();
  if (a.has("json")) {
    std::printf("{\"dataset\": %s, \"format\": %s, \"odometry\": %s, \"odometry_synthetic\": %s,\n",
                jsonString(in.source).c_str(), jsonString(in.format).c_str(),
                jsonString(in.odometry_source).c_str(), in.odometry_synthetic ? "true" : "false");
    std::printf(" \"pairs\": %d, \"skipped\": %d, \"extractor\": %s, \"sampson_threshold_px\": %g,\n"
                " \"depth_prior_m\": [%g, %g], \"landmarks_per_frame\": %.2f, "
                "\"features_per_frame\": %.2f,\n \"matchers\": [\n",
                s.pairs, s.skipped, jsonString(o.extractor).c_str(), o.sampson_threshold_px,
                o.min_depth_m, o.max_depth_m, s.landmarks_per_frame, s.features_per_frame);
    for (std::size_t i = 0; i < s.rows.size(); ++i) {
      const auto& r = s.rows[i];
      std::printf("  {\"matcher\": %s, \"gated\": %s, \"precision\": %.4f, \"matches_per_frame\": "
                  "%.2f, \"correct_per_frame\": %.2f, \"returned\": %ld, \"correct\": %ld}%s\n",
                  jsonString(r.matcher).c_str(), r.gated ? "true" : "false", r.precision,
                  r.matches_per_frame, r.correct_per_frame, r.returned, r.correct,
                  i + 1 < s.rows.size() ? "," : "");
    }
    std::printf(" ]}\n");
  } else {
    std::printf("# %s (%s), %d pairs scored, %d skipped; %s %d features; odometry %s\n",
                in.source.c_str(), in.format.c_str(), s.pairs, s.skipped, o.extractor.c_str(),
                o.max_features, in.odometry_source.c_str());
    std::printf("# depth prior [%g, %g] m; correct: Sampson distance < %g px; %.1f landmarks "
                "offered and %.1f features per frame\n",
                o.min_depth_m, o.max_depth_m, o.sampson_threshold_px, s.landmarks_per_frame,
                s.features_per_frame);
    std::printf("%-16s %-6s %9s %8s %8s\n", "matcher", "gated", "precision", "matches", "correct");
    for (const auto& r : s.rows)
      std::printf("%-16s %-6s %9.4f %8.1f %8.1f\n", r.matcher.c_str(), r.gated ? "yes" : "no",
                  r.precision, r.matches_per_frame, r.correct_per_frame);
  }
  return std::fflush(stdout) == 0 ? 0 : 1;
}

Command makeCommand() {
  Command c;
  c.name = "match-sequence";
  c.summary = "match each frame with the next by every matcher; score against epipolar truth";
  c.usage = "monoscope-cli match-sequence --dataset PATH [--json] [--threshold PX]";
  c.details =
      "Each frame's features (SURF by default) are matched with the next frame's by every\n"
      "matcher: hungarian (descriptor + spatial cost) and each baseline both ungated and gated\n"
      "(match_gate_baselines). The spatial prediction comes from the ODOMETRY (with KITTI: set\n"
      "data_odometry_from_truth=true) and a depth prior along the ray (--min-depth..--max-depth,\n"
      "uniform in inverse depth), never from the truth. A match is correct when its Sampson\n"
      "distance to the ground-truth relative pose's epipolar geometry is under --threshold px\n"
      "(blind to errors along the epipolar line: an upper bound). docs/real-images.md.";
  c.options = {{"dataset", 1, false, "PATH", "the image sequence (KITTI, native, TUM, ...)"},
               {"json", 0, false, "", "print {\"matchers\": [...]} as JSON"},
               {"threshold", 1, false, "PX", "Sampson distance threshold, px (default 2)"},
               {"extractor", 1, false, "NAME", "surf|usurf|sift (default surf)"},
               {"features", 1, false, "N", "at most N features per image (default 1000)"},
               {"min-depth", 1, false, "M", "depth prior's nearest point, m (default 3)"},
               {"max-depth", 1, false, "M", "depth prior's farthest point, m (default 100)"},
               {"depths", 1, false, "N", "depth hypotheses per feature (default 16)"},
               {"pose-samples", 1, false, "N", "odometry-noise samples per pair (default 16)"},
               {"meas-sigma", 1, false, "PX", "feature localisation noise, px (default 1)"},
               {"pairs", 1, false, "N", "score only the first N pairs (default all)"}};
  for (auto& o : paramOptions()) c.options.push_back(o);
  c.run = runMatchSequence;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
