// monoscope-cli match: match the features of two images with one of the matchers, and score
// the matches against a homography.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "cli.h"
#include "monoscope/error.h"
#include "monoscope/match_eval.h"
#include "monoscope/matching.h"

namespace monoscope::cli {
namespace {

int runMatch(const Args& a) {
  ParamSet p = paramsFromArgs(a);
  if (a.has("matcher")) {
    std::string why;
    if (!p.setText("match_matcher", a.value("matcher"), &why)) throw UsageError("--matcher: " + why);
  }
  const MatchOptions mo = MatchOptions::fromParams(p);
  PairEvalOptions eo;
  eo.seed = p.seed();
  if (a.has("sigma")) eo.sigma_px = a.number("sigma");
  if (a.has("meas-sigma")) eo.meas_sigma_px = a.number("meas-sigma");
  if (a.has("tolerance")) eo.tolerance_px = a.number("tolerance");
  if (!(eo.sigma_px > 0.0)) throw UsageError("--sigma must be > 0 (pixels)");
  if (!(eo.meas_sigma_px >= 0.0)) throw UsageError("--meas-sigma must be >= 0 (pixels)");
  if (!(eo.tolerance_px > 0.0)) throw UsageError("--tolerance must be > 0 (pixels)");
  const long long maxFeatures = a.has("features") ? a.integer("features") : 1000;
  if (maxFeatures < 1 || maxFeatures > 100000) throw UsageError("--features must be in [1, 100000]");
  const bool haveH = a.has("homography");
  const Eigen::Matrix3d H = haveH ? readHomographyMatrix(a.value("homography")) : Eigen::Matrix3d::Identity();

  const std::string imgA = a.positionals().at(0), imgB = a.positionals().at(1);
  const std::string extractor = a.valueOr("extractor", "sift");
  if (extractor != "sift" && extractor != "surf" && extractor != "usurf")
    throw UsageError("--extractor must be sift, surf or usurf");
  const ImageFeatures fa = extractImageFeatures(imgA, extractor, static_cast<int>(maxFeatures), p);
  const ImageFeatures fb = extractImageFeatures(imgB, extractor, static_cast<int>(maxFeatures), p);
  const PairInput pin = makePairInput(fa, fb, H, eo);
  const MatchResult r = matchFeatures(pin.input, mo);

  const bool summary = a.has("summary");
  if (!summary) {
    std::printf("# matcher %s, features %s: %d landmarks (A's keypoints predicted inside B), "
                "%d features of B; sigma %g px, meas sigma %g px\n",
                r.matcher.c_str(), fa.extractor.c_str(), r.landmarks, r.features, eo.sigma_px,
                eo.meas_sigma_px);
    std::printf("# kp_a kp_b xa ya xb yb cost desc_dist mahal2\n");
    for (const Match& m : r.matches) {
      const int ka = pin.landmark_index[static_cast<std::size_t>(m.landmark)];
      const auto& pa = fa.keypoints[static_cast<std::size_t>(ka)].pt;
      const auto& pb = fb.keypoints[static_cast<std::size_t>(m.feature)].pt;
      std::printf("%d %d %.2f %.2f %.2f %.2f %.6g %.6g %.6g\n", ka, m.feature, pa.x, pa.y, pb.x,
                  pb.y, m.cost, m.desc_dist, m.mahal2);
    }
  }
  if (haveH) {
    const MatchScore s = scoreMatches(r, pin.landmark_px, pin.input.feature_px, H, eo.tolerance_px);
    std::printf("%smatcher %s precision %.4f recall %.4f (correct %d, returned %d, possible %d; "
                "tolerance %g px, sigma %g px)\n",
                summary ? "" : "# ", r.matcher.c_str(), s.precision, s.recall, s.correct,
                s.returned, s.possible, eo.tolerance_px, eo.sigma_px);
  } else if (summary) {
    std::printf("matcher %s returned %zu matches (no --homography: no truth to score against)\n",
                r.matcher.c_str(), r.matches.size());
  }
  return std::fflush(stdout) == 0 ? 0 : 1;
}

Command makeCommand() {
  Command c;
  c.name = "match";
  c.summary = "match the features of two images; with a homography, score precision and recall";
  c.usage =
      "monoscope-cli match --matcher hungarian|hungarian-desc|nn|ratio|mutual IMG_A IMG_B "
      "[--homography H] [--sigma PX]";
  c.details =
      "Extracts features from both images (--extractor: OpenCV's SIFT by default, or the\n"
      "project's SURF / U-SURF, whose Laplacian signs then gate pairs; at most --features each,\n"
      "one keypoint per location). The features\n"
      "of A act as landmarks: each one's predicted position in B is H*x plus Gaussian noise of\n"
      "standard deviation --sigma px per axis (seeded from the seed parameter), and the matcher\n"
      "is told the innovation covariance (sigma^2 + meas_sigma^2) I. Without --homography, H is\n"
      "the identity (consecutive video frames) and nothing is scored. Only landmarks predicted\n"
      "inside B are matched. Prints one match per line (keypoint indices in A and B, positions,\n"
      "cost, descriptor distance, squared Mahalanobis distance); with --homography a last line\n"
      "gives precision and recall against the truth |H*x_a - x_b| < --tolerance px.\n"
      "The cost weights, gate and non-match cost are the match_* parameters (--set name=value).";
  c.options = {{"matcher", 1, false, "NAME", "hungarian|hungarian-desc|nn|ratio|mutual (default: match_matcher)"},
               {"homography", 1, false, "H", "3x3 homography file mapping A to B (Oxford format)"},
               {"sigma", 1, false, "PX", "prediction noise standard deviation, px (default 5)"},
               {"meas-sigma", 1, false, "PX", "feature localisation noise in the covariance, px (default 1)"},
               {"tolerance", 1, false, "PX", "truth threshold, px (default 3)"},
               {"extractor", 1, false, "NAME", "sift|surf|usurf (default sift)"},
               {"features", 1, false, "N", "at most N features per image (default 1000)"},
               {"summary", 0, false, "", "print only the score line"}};
  for (auto& o : paramOptions()) c.options.push_back(o);
  c.minPositionals = 2;
  c.maxPositionals = 2;
  c.run = runMatch;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
