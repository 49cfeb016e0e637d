// Feature matching: the cost and its gates, the Hungarian matcher against the baselines on
// constructed cases, input errors, and the Oxford claim (graf, boat, bikes 1->2).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/match_eval.h"
#include "monoscope/matching.h"
#include "monoscope/params.h"
#include "test_support.h"

using namespace monoscope;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

cv::Mat descRows(const std::vector<std::vector<float>>& rows) {
  cv::Mat m(static_cast<int>(rows.size()), static_cast<int>(rows.at(0).size()), CV_32F);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) m.at<float>(r, c) = rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
  return m;
}

// Two landmarks with the SAME descriptor, predicted at (100, 100) and (200, 100); two features
// with that descriptor at (201, 101) and (99, 99), and one far-away feature.
MatchInput twinInput() {
  MatchInput in;
  in.landmark_desc = descRows({{1, 0, 0}, {1, 0, 0}});
  in.feature_desc = descRows({{1, 0.05f, 0}, {1, 0, 0.05f}, {0, 1, 0}});
  in.predicted_px = {{100, 100}, {200, 100}};
  in.innovation_cov_px2 = {Eigen::Matrix2d::Identity() * 4.0, Eigen::Matrix2d::Identity() * 4.0};
  in.feature_px = {{201, 101}, {99, 99}, {400, 300}};
  return in;
}

MatchOptions withMatcher(const std::string& m) {
  MatchOptions o;
  o.match_matcher = m;
  return o;
}

}  // namespace

TEST(Matching, CostIsWeightedDescriptorPlusMahalanobisAndGatesAreMarked) {
  MatchInput in = twinInput();
  in.innovation_cov_px2[1] << 4.0, 1.0, 1.0, 9.0;  // a full covariance
  MatchOptions o = withMatcher("hungarian");
  o.match_w_desc = 2.0;
  o.match_w_space = 0.3;
  const MatchResult r = matchFeatures(in, o);
  ASSERT_EQ(r.landmarks, 2);
  ASSERT_EQ(r.features, 3);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector2d e = in.feature_px[static_cast<std::size_t>(j)] - in.predicted_px[static_cast<std::size_t>(i)];
      const double m2 = e.dot(in.innovation_cov_px2[static_cast<std::size_t>(i)].inverse() * e);
      EXPECT_NEAR(r.mahal2(i, j), m2, 1e-9);
      const cv::Mat a = in.landmark_desc.row(i) / cv::norm(in.landmark_desc.row(i));
      const cv::Mat b = in.feature_desc.row(j) / cv::norm(in.feature_desc.row(j));
      EXPECT_NEAR(r.desc_dist(i, j), cv::norm(a - b), 1e-6);
      if (m2 > o.match_gate_chi2) {
        EXPECT_EQ(r.gateAt(i, j), GateStatus::OutsideGate);
        EXPECT_EQ(r.cost(i, j), kInf);
      } else {
        EXPECT_EQ(r.gateAt(i, j), GateStatus::Allowed);
        EXPECT_NEAR(r.cost(i, j), 2.0 * r.desc_dist(i, j) + 0.3 * m2, 1e-9);
      }
    }
  EXPECT_EQ(r.gateAt(0, 2), GateStatus::OutsideGate);
  EXPECT_EQ(r.gateAt(0, 0), GateStatus::OutsideGate);
}

TEST(Matching, SpatialTermResolvesIdenticalDescriptorsWhereDescriptorsAloneCannot) {
  const MatchInput in = twinInput();
  const MatchResult h = matchFeatures(in, withMatcher("hungarian"));
  ASSERT_EQ(h.matches.size(), 2u);
  EXPECT_EQ(h.landmark_to_feature[0], 1);  // (100, 100) -> (99, 99)
  EXPECT_EQ(h.landmark_to_feature[1], 0);  // (200, 100) -> (201, 101)
  EXPECT_TRUE(h.featureIsNewCandidate(2));
  EXPECT_FALSE(h.landmarkUnmatched(0));
  EXPECT_NEAR(h.total_cost, h.matches[0].cost + h.matches[1].cost + 0.5 * h.nonmatch_cost, 1e-12);
  // Descriptors only: both landmarks look the same, and nn sends both to one feature.
  const MatchResult nn = matchFeatures(in, withMatcher("nn"));
  ASSERT_EQ(nn.matches.size(), 2u);
  EXPECT_EQ(nn.matches[0].feature, nn.matches[1].feature);
  EXPECT_EQ(nn.feature_to_landmark[static_cast<std::size_t>(nn.matches[0].feature)], 0);  // lowest index on ties
  // Mutual keeps only one of them; the ratio test rejects both (d1 close to d2).
  EXPECT_EQ(matchFeatures(in, withMatcher("mutual")).matches.size(), 1u);
  EXPECT_EQ(matchFeatures(in, withMatcher("ratio")).matches.size(), 0u);
  // The descriptor-only Hungarian is one-to-one but blind to position: total descriptor cost
  // is the same either way, so at least one of its pairs is far from its prediction.
  const MatchResult hd = matchFeatures(in, withMatcher("hungarian-desc"));
  EXPECT_EQ(hd.matches.size(), 2u);
  EXPECT_EQ(hd.mahal2.size(), 6);  // spatial input is kept for display even when unused
}

TEST(Matching, LaplacianSignsForbidOnlyWhenBothKnownAndDifferent) {
  MatchInput in = twinInput();
  in.landmark_sign = {+1, 0};
  in.feature_sign = {-1, -1, +1};
  const MatchResult r = matchFeatures(in, withMatcher("hungarian"));
  EXPECT_EQ(r.gateAt(0, 1), GateStatus::SignMismatch);  // +1 vs -1
  EXPECT_EQ(r.gateAt(0, 2), GateStatus::OutsideGate);   // same sign, but far
  EXPECT_EQ(r.gateAt(1, 0), GateStatus::Allowed);       // 0 = unknown never forbids
  EXPECT_EQ(r.landmark_to_feature[0], -1);              // its only gated-in feature is forbidden
  EXPECT_EQ(r.landmark_to_feature[1], 0);
  const MatchResult nn = matchFeatures(in, withMatcher("nn"));
  EXPECT_EQ(nn.gateAt(0, 1), GateStatus::SignMismatch);  // baselines honour the sign too
  EXPECT_EQ(nn.landmark_to_feature[0], 2);
}

TEST(Matching, NonMatchCostLeavesExpensivePairsUnmatched) {
  MatchInput in = twinInput();
  MatchOptions o = withMatcher("hungarian");
  o.match_nonmatch_cost = 1e-3;  // below every pair's cost
  const MatchResult r = matchFeatures(in, o);
  EXPECT_TRUE(r.matches.empty());
  EXPECT_NEAR(r.total_cost, 5 * 0.5e-3, 1e-15);  // 2 landmarks + 3 features unmatched
  for (int j = 0; j < 3; ++j) EXPECT_TRUE(r.featureIsNewCandidate(j));
}

TEST(Matching, GatedBaselinesForbidPairsOutsideTheSpatialGate) {
  // Identical descriptors: ungated, every baseline pairs landmark 0 with feature 0 (the first
  // nearest, 100 px away); with the hungarian matcher's gate it must take feature 1 (1.4 px).
  const MatchInput in = twinInput();
  for (const std::string m : {"hungarian-desc", "nn", "mutual"}) {
    MatchOptions o = withMatcher(m);
    o.match_gate_baselines = true;
    const MatchResult r = matchFeatures(in, o);
    EXPECT_EQ(r.landmark_to_feature[0], 1) << m;
    EXPECT_EQ(r.landmark_to_feature[1], 0) << m;
    EXPECT_EQ(r.gate[0 * 3 + 2], GateStatus::OutsideGate) << m;
    EXPECT_TRUE(std::isinf(r.cost(0, 2))) << m;
    // The gate adds no spatial term: an allowed pair costs its descriptor term alone.
    EXPECT_DOUBLE_EQ(r.cost(0, 1), o.match_w_desc * r.desc_dist(0, 1)) << m;
  }
  MatchInput bare = twinInput();
  bare.predicted_px.clear();
  bare.innovation_cov_px2.clear();
  bare.feature_px.clear();
  MatchOptions o = withMatcher("nn");
  o.match_gate_baselines = true;
  try {
    matchFeatures(bare, o);
    ADD_FAILURE() << "gated nn without predictions was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("match_gate_baselines"), std::string::npos) << e.what();
  }
}

TEST(Matching, BadInputGivesClearErrors) {
  auto expectError = [](const MatchInput& in, const std::string& matcher, const std::string& part) {
    test::expectError([&] { matchFeatures(in, withMatcher(matcher)); }, part);
  };
  MatchInput a = twinInput();
  a.innovation_cov_px2[1] << 1.0, 2.0, 2.0, 1.0;  // indefinite
  expectError(a, "hungarian", "landmark 1: innovation covariance is not symmetric positive definite");
  MatchInput b = twinInput();
  b.feature_px.pop_back();
  expectError(b, "hungarian", "feature_px has 2 entries for 3 features");
  MatchInput c = twinInput();
  c.predicted_px.clear();
  c.innovation_cov_px2.clear();
  c.feature_px.clear();
  expectError(c, "hungarian", "needs predicted_px");
  EXPECT_NO_THROW(matchFeatures(c, withMatcher("hungarian-desc")));
  MatchInput d = twinInput();
  d.feature_sign = {1, 2, 0};
  expectError(d, "nn", "feature 1: Laplacian sign must be -1, 0 or +1");
  MatchInput e = twinInput();
  e.feature_desc.convertTo(e.feature_desc, CV_8U);
  expectError(e, "nn", "must be CV_32F");
  MatchInput f = twinInput();
  f.predicted_px[0].x() = std::numeric_limits<double>::quiet_NaN();
  expectError(f, "hungarian", "landmark 0: predicted position is not finite");
  MatchOptions bad = withMatcher("nn");
  bad.match_ratio = 2.0;
  EXPECT_THROW(matchFeatures(twinInput(), bad), Error);
}

TEST(Matching, ParametersAreInTheGlobalTable) {
  const ParamSet p;
  EXPECT_EQ(p.choice("match_matcher"), "hungarian");
  const MatchOptions o = MatchOptions::fromParams(p);
  EXPECT_EQ(o.match_gate_chi2, MatchOptions{}.match_gate_chi2);
  const ParamDef* d = p.table().find("match_w_space");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->unit, "cost/chi2");
  EXPECT_EQ(matcherNames().size(), 5u);
}

// ---- Oxford: precision and recall against the homography's truth ----

namespace {

struct PairData {
  PairInput in;
  Eigen::Matrix3d H;
};

// The pair at each seed of the prediction noise (sigma 5 px; the features are extracted once).
std::vector<PairData> loadPairSeeds(const std::string& seq, const std::string& ext,
                                    const std::string& extractor, const std::vector<int>& seeds) {
  const std::string dir = test::sharedDataDir() + "/oxford/" + seq;
  const ImageFeatures a = extractImageFeatures(dir + "/img1." + ext, extractor, 1000, ParamSet());
  const ImageFeatures b = extractImageFeatures(dir + "/img2." + ext, extractor, 1000, ParamSet());
  std::vector<PairData> out;
  for (int seed : seeds) {
    PairData p;
    p.H = readHomographyMatrix(dir + "/H1to2p");
    PairEvalOptions o;
    o.seed = static_cast<std::uint64_t>(seed);
    p.in = makePairInput(a, b, p.H, o);
    out.push_back(std::move(p));
  }
  return out;
}

PairData loadPair(const std::string& seq, const std::string& ext,
                  const std::string& extractor = "sift") {
  return loadPairSeeds(seq, ext, extractor, {42}).front();  // sigma 5 px, seed 42
}

MatchScore score(const PairData& p, const MatchOptions& o) {
  const MatchResult r = matchFeatures(p.in.input, o);
  return scoreMatches(r, p.in.landmark_px, p.in.input.feature_px, p.H, 3.0);
}

// The seeds of the prediction noise the claim is checked at: the first five of
// eval/matchers.sweep.json (docs/sweeps.md, "Matchers", has the 20-seed figures of the default
// operating points). The claim holds at a seed when the Hungarian beats the baseline at matched
// recall there; a claimed baseline must be beaten at all five. CI budget (issue 21: about 6
// minutes on a 2-core machine for the multi-seed goal tests): the features are extracted once per
// pair, each seed adds 38 matchings; the seven MatchingOxford tests measured 99 CPU s at five
// seeds (most of it the four extra seeds' matchings on the SIFT pairs).
const std::vector<int> kClaimSeeds = {42, 1, 2, 3, 4};

// The claim: for every operating point of every baseline (nn, mutual; ratio for thresholds
// 0.7, 0.8 (Lowe's) and 0.9; hungarian-desc for non-match costs 0.6 .. 1.4), some operating
// point of the Hungarian matcher with the spatial term (default weights and gate, non-match
// cost from 0.3 to 1.6) has equal or better recall AND strictly higher precision.
// Checked at each of the five seeds of the prediction noise (kClaimSeeds). Where it does not
// hold at all five, the count of seeds at which it does is named in the test (docs/matching.md,
// "Over five seeds", gives the numbers):
// * the ratio test at 0.6 (SIFT: graf 0, boat 3, bikes 2 of 5; SURF: boat 2, bikes 1 of 5): at
//   very high precision its rejection of ambiguous descriptors beats position;
// * the ratio test at 0.7 (SIFT boat and bikes, SURF graf: 4 of 5), at 0.9 (SURF bikes: 4 of 5);
// * nn with SURF on graf 1->2 and bikes 1->2 (0 of 5): nn's recall is above the Hungarian's
//   ceiling: nn credits two landmarks for one feature (near-duplicate detections a few px
//   apart), which a one-to-one matcher cannot. There the Hungarian's precision at its highest
//   recall is asserted to beat nn's by 10 points instead (5 of 5), and its recall within 0.03 of
//   nn's holds at 2 (graf) and 4 (bikes) of 5;
// * SIFT's default operating point: more precise than ratio 0.8 on boat at 4 of 5, precision
//   above 0.85 on bikes at 4 of 5 (0.844 at seed 4).
// With the project's SURF (extractor "surf") the same claim is made with w_space 0.01 (chosen on
// the 1->3 pairs, which the claim does not use: the fewest failed baselines over w_space 0.005,
// 0.01, 0.02, 0.05, 0.1) and non-match costs from 0.1: SURF's descriptor distances are smaller.
// held: the measured number of the five seeds at which a check holds, for the checks that do
// not hold at all five (a baseline's name: beaten at matched recall; "default vs NAME": the
// default operating point more precise; "default precision", "default recall": above 0.85 and
// 0.6; "nn top precision", "nn top recall": the highest-recall Hungarian point more than 10
// points more precise than nn, within 0.03 of its recall). Every other check must hold at all
// five. Each count is asserted exactly, so a verdict that changes either way fails the test.
void checkClaim(const std::string& seq, const std::string& ext, const std::string& extractor,
                const std::map<std::string, int>& held, bool nnByTopPoint = false) {
  const bool surf = extractor == "surf";
  const int n = static_cast<int>(kClaimSeeds.size());
  std::map<std::string, int> count;
  const auto expectHeld = [&](const std::string& check) {
    const auto it = held.find(check);
    const int want = it == held.end() ? n : it->second;
    std::printf("%s %s 1->2: %-28s holds at %d of %d seeds%s\n", extractor.c_str(), seq.c_str(),
                check.c_str(), count[check], n, want < n ? " (named exception)" : "");
    EXPECT_EQ(count[check], want) << extractor << " " << seq << " 1->2: " << check << " holds at "
                                  << count[check] << " of " << n << " seeds, " << want << " expected";
  };
  struct Point {
    std::string name;
    MatchOptions o;
  };
  std::vector<Point> baselines = {{"nn", withMatcher("nn")}, {"mutual", withMatcher("mutual")}};
  for (const char* t : {"0.6", "0.7", "0.8", "0.9"}) {
    Point b{std::string("ratio ") + t, withMatcher("ratio")};
    b.o.match_ratio = std::stod(t);
    baselines.push_back(b);
  }
  for (double nm : {0.6, 0.8, 1.0, 1.2, 1.4}) {
    Point b{"hungarian-desc " + std::to_string(nm), withMatcher("hungarian-desc")};
    b.o.match_nonmatch_cost = nm;
    baselines.push_back(b);
  }
  const std::vector<PairData> seeds = loadPairSeeds(seq, ext, extractor, kClaimSeeds);
  for (std::size_t si = 0; si < seeds.size(); ++si) {
    const PairData& p = seeds[si];
    const int seed = kClaimSeeds[si];
    std::vector<MatchScore> curve;
    for (double nm = surf ? 0.1 : 0.3; nm <= 1.6 + 1e-9; nm += 0.05) {
      MatchOptions o = withMatcher("hungarian");
      o.match_nonmatch_cost = nm;
      if (surf) o.match_w_space = 0.01;
      curve.push_back(score(p, o));
    }
    // The default operating point alone already beats nn, mutual and ratio 0.8 on precision.
    const MatchScore def = score(p, withMatcher("hungarian"));
    for (std::size_t bi = 0; bi < baselines.size(); ++bi) {
      const Point& b = baselines[bi];
      const MatchScore s = score(p, b.o);
      bool dominated = false;
      double bestPrecisionAtRecall = 0.0;
      for (const MatchScore& h : curve)
        if (h.recall >= s.recall) {
          bestPrecisionAtRecall = std::max(bestPrecisionAtRecall, h.precision);
          dominated = dominated || h.precision > s.precision;
        }
      count[b.name] += dominated;
      std::printf("%s %s 1->2 seed %d: %-22s P %.4f R %.4f | best Hungarian P at R >= %.4f: %.4f %s\n",
                  extractor.c_str(), seq.c_str(), seed, b.name.c_str(), s.precision, s.recall,
                  s.recall, bestPrecisionAtRecall, dominated ? "beaten" : "NOT beaten");
      if (!surf && (b.name == "nn" || b.name == "mutual" || b.name == "ratio 0.8"))
        count["default vs " + b.name] += def.precision > s.precision;
    }
    if (nnByTopPoint) {
      // nn not claimed at matched recall: the Hungarian's highest-recall point must still be
      // far more precise than nn and within 0.03 of its recall.
      const MatchScore nn = score(p, withMatcher("nn"));
      const MatchScore* top = &curve.front();
      for (const MatchScore& h : curve)
        if (h.recall > top->recall) top = &h;
      count["nn top precision"] += top->precision > nn.precision + 0.1;
      count["nn top recall"] += top->recall > nn.recall - 0.03;
      std::printf("%s %s 1->2 seed %d: Hungarian top recall %.4f P %.4f, nn recall %.4f P %.4f\n",
                  extractor.c_str(), seq.c_str(), seed, top->recall, top->precision, nn.recall,
                  nn.precision);
    }
    if (!surf) {
      count["default recall"] += def.recall > 0.6;
      count["default precision"] += def.precision > 0.85;
      std::printf("%s %s 1->2 seed %d: default hungarian P %.4f R %.4f\n", extractor.c_str(),
                  seq.c_str(), seed, def.precision, def.recall);
    }
  }
  for (const Point& b : baselines) expectHeld(b.name);
  if (!surf)
    for (const char* c : {"default vs nn", "default vs mutual", "default vs ratio 0.8",
                          "default precision", "default recall"})
      expectHeld(c);
  if (nnByTopPoint) {
    expectHeld("nn top precision");
    expectHeld("nn top recall");
  }
}

}  // namespace

// The named exceptions, measured at seeds 42, 1-4 (docs/matching.md).
TEST(MatchingOxford, HungarianWithSpatialTermBeatsUngatedBaselinesExceptNamedOnGraf12) {
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/graf");
  checkClaim("graf", "ppm", "sift", {{"ratio 0.6", 0}});
}

TEST(MatchingOxford, HungarianWithSpatialTermBeatsUngatedBaselinesExceptNamedOnBoat12) {
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/boat");
  checkClaim("boat", "pgm", "sift",
             {{"ratio 0.6", 3}, {"ratio 0.7", 4}, {"default vs ratio 0.8", 4}});
}

TEST(MatchingOxford, HungarianWithSpatialTermBeatsUngatedBaselinesExceptNamedOnBikes12) {
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/bikes");
  checkClaim("bikes", "ppm", "sift", {{"ratio 0.6", 2}, {"ratio 0.7", 4}, {"default precision", 4}});
}

TEST(MatchingOxford, HungarianWithSpatialTermBeatsUngatedBaselinesExceptNamedOnGraf12Surf) {
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/graf");
  checkClaim("graf", "ppm", "surf", {{"nn", 0}, {"ratio 0.7", 4}, {"nn top recall", 2}}, true);
}

TEST(MatchingOxford, HungarianWithSpatialTermBeatsUngatedBaselinesExceptNamedOnBoat12Surf) {
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/boat");
  checkClaim("boat", "pgm", "surf", {{"ratio 0.6", 2}});
}

TEST(MatchingOxford, HungarianWithSpatialTermBeatsUngatedBaselinesExceptNamedOnBikes12Surf) {
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/bikes");
  checkClaim("bikes", "ppm", "surf",
             {{"nn", 0}, {"ratio 0.6", 1}, {"ratio 0.9", 4}, {"nn top recall", 4}}, true);
}

TEST(MatchingOxford, SameSeedSameMatches) {
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/boat");
  const PairData p = loadPair("boat", "pgm");
  const PairData q = loadPair("boat", "pgm");
  const MatchResult a = matchFeatures(p.in.input, withMatcher("hungarian"));
  const MatchResult b = matchFeatures(q.in.input, withMatcher("hungarian"));
  EXPECT_EQ(a.landmark_to_feature, b.landmark_to_feature);
  EXPECT_EQ(a.total_cost, b.total_cost);
  EXPECT_GT(a.components, 1);  // the gate splits the problem
}

// ---- CLI ----

TEST(MatchingCli, MatchPrintsMatchesAndScore) {
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/boat");
  const std::string dir = test::sharedDataDir() + "/oxford/boat";
  const auto r = test::runCommand(test::cliPath() + " match --matcher hungarian " + dir +
                                  "/img1.pgm " + dir + "/img2.pgm --homography " + dir +
                                  "/H1to2p --sigma 5");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("# kp_a kp_b xa ya xb yb cost desc_dist mahal2"), std::string::npos);
  EXPECT_NE(r.out.find("matcher hungarian precision 0."), std::string::npos) << r.out;
  const auto bad = test::runCommand(test::cliPath() + " match --matcher greedy a b");
  EXPECT_EQ(bad.exitCode, 2);
  const auto missing = test::runCommand(test::cliPath() + " match " + dir + "/nope.pgm " + dir + "/img2.pgm");
  EXPECT_EQ(missing.exitCode, 1);
  EXPECT_NE(missing.err.find("nope.pgm: cannot read image"), std::string::npos) << missing.err;
}

TEST(Matching, EmptyInputsGiveEmptyResults) {
  for (const std::string& m : matcherNames()) {
    MatchInput in = twinInput();
    in.landmark_desc = cv::Mat(0, 3, CV_32F);
    in.predicted_px.clear();
    in.innovation_cov_px2.clear();
    const MatchResult r = matchFeatures(in, withMatcher(m));
    EXPECT_EQ(r.landmarks, 0) << m;
    EXPECT_EQ(r.features, 3) << m;
    EXPECT_TRUE(r.matches.empty()) << m;
    EXPECT_EQ(r.feature_to_landmark, std::vector<int>(3, -1)) << m;
  }
}

TEST(Matching, HomographyFileErrorsNameFileAndLine) {
  const std::string dir = test::tempDir("homography");
  {
    std::ofstream f(dir + "/h.txt");
    f << "1 0 0\n0 1 0\n0 0 x\n";
  }
  try {
    readHomographyMatrix(dir + "/h.txt");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/h.txt:3: 'x' is not a finite number"), std::string::npos) << e.what();
  }
  {
    std::ofstream f(dir + "/short.txt");
    f << "1 0 0\n0 1 0\n";
  }
  EXPECT_THROW(readHomographyMatrix(dir + "/short.txt"), Error);
  EXPECT_THROW(readHomographyMatrix(dir + "/missing.txt"), Error);
  {
    std::ofstream f(dir + "/ok.txt");
    f << "2 0 10\n0 2 -5\n0 0 1\n";
  }
  const Eigen::Matrix3d H = readHomographyMatrix(dir + "/ok.txt");
  EXPECT_TRUE(applyHomography(H, {1.0, 2.0}).isApprox(Eigen::Vector2d(12.0, -1.0)));
}
