// Feature matching on a simulated loop log (640x480, photograph textures): every matcher's
// precision and recall against the truth from the simulator's geometry, with the prediction
// from a perturbed pose carried by the noisy odometry (match_eval.h, docs/matching.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/match_eval.h"
#include "monoscope/matching.h"
#include "monoscope/params.h"
#include "monoscope/simulator.h"

using namespace monoscope;

namespace {

SimulatorOptions loopOptions() {
  SimulatorOptions so = SimulatorOptions::fromParams(ParamSet());
  so.sim_trajectory = "loop";
  so.sim_frames = 40;
  so.seed = 42;
  so.allow_procedural_textures = false;  // the photographs (Debian's opencv-doc)
  return so;
}

SimPairEvalOptions pairOptions(const std::string& extractor) {
  SimPairEvalOptions o;
  o.extractor = extractor;
  o.gap = 2;     // 12 cm apart
  o.stride = 2;  // 19 pairs
  o.max_features = 500;
  return o;
}

MatchOptions withMatcher(const std::string& m) {
  MatchOptions o;
  o.match_matcher = m;
  return o;
}

struct Point {
  std::string name;
  MatchOptions o;
};

std::vector<Point> baselines() {
  std::vector<Point> b = {{"nn", withMatcher("nn")}, {"mutual", withMatcher("mutual")}};
  for (double t : {0.6, 0.7, 0.8, 0.9}) {
    Point p{"ratio " + std::to_string(t).substr(0, 3), withMatcher("ratio")};
    p.o.match_ratio = t;
    b.push_back(p);
  }
  for (double nm : {0.6, 0.8, 1.0, 1.2, 1.4}) {
    Point p{"hungarian-desc " + std::to_string(nm).substr(0, 3), withMatcher("hungarian-desc")};
    p.o.match_nonmatch_cost = nm;
    b.push_back(p);
  }
  return b;
}

void printScore(const std::string& what, const MatchScore& s) {
  std::printf("| %s | %.4f / %.4f (%d of %d, %d possible) |\n", what.c_str(), s.precision, s.recall,
              s.correct, s.returned, s.possible);
}

// The claim at matched recall, as on the Oxford pairs: for every baseline operating point some
// non-match cost of the Hungarian matcher (0.3 .. 1.6, defaults otherwise) gives equal or
// better recall and strictly higher precision. Returns, per baseline, the best Hungarian
// precision at equal or better recall minus the baseline's precision (> 0: the claim holds).
std::vector<std::pair<std::string, double>> claimMargins(const std::vector<SimPair>& pairs, const std::string& tag,
                                                         double w_space, MatchScore* top) {
  std::vector<std::pair<double, MatchScore>> curve;
  for (double nm = 0.1; nm <= 1.6 + 1e-9; nm += 0.05) {
    MatchOptions o = withMatcher("hungarian");
    o.match_nonmatch_cost = nm;
    o.match_w_space = w_space;
    curve.emplace_back(nm, scoreSimulatedPairs(pairs, o, 3.0));
  }
  *top = curve.front().second;
  for (const auto& c : curve)
    if (c.second.recall > top->recall) *top = c.second;
  printScore(tag + " hungarian (default)", scoreSimulatedPairs(pairs, withMatcher("hungarian"), 3.0));
  std::vector<std::pair<std::string, double>> margins;
  for (const Point& b : baselines()) {
    const MatchScore s = scoreSimulatedPairs(pairs, b.o, 3.0);
    double bestP = -1.0, bestR = 0.0, bestNm = 0.0;
    for (const auto& [nm, h] : curve)
      if (h.recall >= s.recall && h.precision > bestP) {
        bestP = h.precision;
        bestR = h.recall;
        bestNm = nm;
      }
    const bool ok = bestP > s.precision;
    std::printf("| %s | %s | %.4f / %.4f | %s | %s |\n", tag.c_str(), b.name.c_str(), s.precision,
                s.recall,
                bestP < 0 ? "none"
                          : (std::to_string(bestP).substr(0, 6) + " / " +
                             std::to_string(bestR).substr(0, 6) + " (" +
                             std::to_string(bestNm).substr(0, 4) + ")")
                                .c_str(),
                ok ? "yes" : "**no**");
    margins.emplace_back(b.name, bestP - s.precision);
  }
  return margins;
}

}  // namespace

TEST(MatchingSynthetic, PairsHaveTruthAndCalibratedPredictions) {
  const std::vector<SimPair> pairs = makeSimulatedPairs(loopOptions(), pairOptions("surf"), ParamSet());
  ASSERT_EQ(pairs.size(), 19u);
  int visible = 0, inside = 0, total = 0;
  double nees = 0.0, sigmaSum = 0.0;
  for (const SimPair& sp : pairs) {
    for (const Eigen::Matrix2d& S : sp.input.innovation_cov_px2) sigmaSum += std::sqrt(S.trace() / 2);
    ASSERT_EQ(sp.true_px.size(), static_cast<std::size_t>(sp.input.landmark_desc.rows));
    for (std::size_t i = 0; i < sp.true_px.size(); ++i) {
      ++total;
      if (!sp.true_px[i].allFinite()) continue;
      ++visible;
      const Eigen::Vector2d e = sp.true_px[i] - sp.input.predicted_px[i];
      const double m = e.dot(sp.input.innovation_cov_px2[i].inverse() * e);
      nees += m;
      if (m <= 9.21) ++inside;
    }
  }
  ASSERT_GT(total, 1000);
  EXPECT_GT(visible, total * 8 / 10);
  // The stated covariance is honest: the true projections fall inside the 99 % gate about 99 %
  // of the time (pose errors are shared by every landmark of a pair, so this is loose).
  EXPECT_GT(static_cast<double>(inside) / visible, 0.95) << "NEES mean " << nees / visible;
  std::printf("landmarks %d, visible in b %d, inside the gate %d, mean NEES %.3f, mean innovation "
              "sigma %.1f px\n", total, visible, inside, nees / visible, sigmaSum / total);
}

// What holds (docs/matching.md, "Synthetic sequences"): at matched recall the Hungarian matcher
// with the spatial term has strictly higher precision than mutual, ratio 0.8 and 0.9 and
// hungarian-desc at every non-match cost, and than nn with SIFT. With SIFT the claim does NOT hold
// against the strict ratio tests (0.6, 0.7): there the Hungarian stays below them, by less than
// one point of precision. With SURF (w_space 0.01, as on the Oxford pairs) it holds against them
// (0.984 / 0.861 against ratio 0.6's 0.981 / 0.836) but not against ratio 0.8 and 0.9 (asserted
// as measured), and nn's recall is above the
// Hungarian's ceiling (near-duplicate detections: nn credits two landmarks for one feature); there
// the Hungarian's highest-recall point must be far more precise than nn and within 0.03 of its
// recall.
void checkSynthetic(const std::string& extractor) {
  const bool surf = extractor == "surf";
  const std::vector<SimPair> pairs =
      makeSimulatedPairs(loopOptions(), pairOptions(extractor), ParamSet());
  MatchScore top{};
  const double w_space = surf ? 0.01 : MatchOptions{}.match_w_space;
  for (const auto& [name, margin] : claimMargins(pairs, extractor, w_space, &top)) {
    if (!surf && (name == "ratio 0.6" || name == "ratio 0.7")) {
      EXPECT_GT(margin, -0.01) << extractor << ": " << name;
    } else if (surf && (name == "ratio 0.8" || name == "ratio 0.9")) {
      // Measured verdict, asserted: with the raised-cosine SURF orientation and bilinear
      // descriptor samples these are not beaten (ratio 0.8: 0.9533 against 0.9537 at equal
      // recall; ratio 0.9: recall 0.9296 above the Hungarian's ceiling).
      EXPECT_LE(margin, 0.0) << extractor << ": " << name << " is now beaten; claim it";
    } else if (surf && name == "nn") {
      const MatchScore nn = scoreSimulatedPairs(pairs, withMatcher("nn"), 3.0);
      EXPECT_GT(top.precision, nn.precision + 0.1) << extractor;
      EXPECT_GT(top.recall, nn.recall - 0.03) << extractor;
    } else {
      EXPECT_GT(margin, 0.0) << extractor << ": " << name;
    }
  }
  const MatchScore def = scoreSimulatedPairs(pairs, withMatcher("hungarian"), 3.0);
  EXPECT_GT(def.recall, 0.8) << extractor;
  EXPECT_GT(def.precision, 0.85) << extractor;
}

TEST(MatchingSynthetic, HungarianBeatsAllButLooseRatioTestsAndNnSurf) { checkSynthetic("surf"); }

TEST(MatchingSynthetic, HungarianBeatsAllButStrictRatioTestsSift) { checkSynthetic("sift"); }

TEST(MatchingSynthetic, BadOptionsGiveClearErrors) {
  SimPairEvalOptions o = pairOptions("surf");
  o.gap = 0;
  EXPECT_THROW(makeSimulatedPairs(loopOptions(), o, ParamSet()), Error);
  o = pairOptions("orb");
  SimulatorOptions so = loopOptions();
  so.sim_frames = 3;
  EXPECT_THROW(makeSimulatedPairs(so, o, ParamSet()), Error);
}
