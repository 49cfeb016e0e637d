// Monoscope: matching observed image features to predicted landmarks.
//
//   MatchInput in;                  // landmark descriptors, predictions and covariances, and
//   ...                             // the features' descriptors, positions and signs
//   MatchResult r = matchFeatures(in, MatchOptions::fromParams(params));   // match_*
//   r.landmark_to_feature[i];       // -1 = unmatched
//
// The paper's matcher ("Localization and mapping using a single-perspective camera", IJRST
// 2012): a cost that combines descriptor distance with the squared Mahalanobis distance of the
// prediction, gated (chi-square and Laplacian sign), solved globally by the Hungarian method
// (assignment.h), with a cost for leaving a landmark or a feature unmatched. Baselines (nn,
// ratio, mutual, hungarian-desc) share the interface and the result. Inputs are plain (OpenCV
// descriptor rows, positions, covariances), so any extractor plugs in. docs/matching.md gives
// the cost, the matchers and the figures.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "monoscope/assignment.h"
#include "monoscope/params.h"

// The matching module's parameters: the single definition (see params.h).
#define MONOSCOPE_MATCH_PARAMS(REAL, INT, BOOL, CHOICE)                                        \
  CHOICE(match_matcher, "hungarian", "hungarian|hungarian-desc|nn|ratio|mutual",               \
         "Feature matcher: hungarian = descriptor + spatial cost, solved globally (the "        \
         "paper's); hungarian-desc = the same on the descriptor cost only; nn = nearest "        \
         "neighbour; ratio = Lowe's ratio test; mutual = mutual nearest neighbours")            \
  REAL(match_w_desc, 1.0, 0.0, 1000.0, "cost/L2",                                              \
       "Weight of the descriptor term: cost per unit of L2 distance between descriptors")      \
  REAL(match_w_space, 0.05, 0.0, 1000.0, "cost/chi2",                                           \
       "Weight of the spatial term: cost per unit of squared Mahalanobis distance between "     \
       "a feature and a landmark's predicted projection")                                       \
  REAL(match_gate_chi2, 9.21, 0.0, 1.0e6, "chi2 (2 dof)",                                      \
       "Spatial gate: pairs whose squared Mahalanobis distance exceeds this are forbidden "     \
       "(5.99 = 95%, 9.21 = 99%, 13.8 = 99.9% of true pairs kept)")                             \
  REAL(match_nonmatch_cost, 0.8, 0.0, 1.0e6, "cost",                                           \
       "Cost of leaving a landmark and a feature unmatched (half each): a pair costing at "     \
       "least this is never matched")                                                          \
  REAL(match_ratio, 0.8, 0.0, 1.0, "",                                                         \
       "Ratio-test baseline: keep a nearest neighbour when its distance is below this "         \
       "times the second nearest's")                                                           \
  BOOL(match_normalize_desc, true,                                                             \
       "Normalise descriptors to unit L2 norm before taking distances (so d lies in [0, 2])")  \
  BOOL(match_gate_baselines, false,                                                            \
       "Give the baselines (hungarian-desc, nn, ratio, mutual) the hungarian matcher's "        \
       "spatial gate (match_gate_chi2) and sign test, so that comparisons are fair; needs "    \
       "predicted positions")

namespace monoscope {

struct MatchOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_MATCH_PARAMS)

  static ParamModule paramModule();
  static MatchOptions fromParams(const ParamSet& p);
  void toParams(ParamSet* p) const;
  bool IsValid(std::string* why) const;
};

// What the matcher is given. Rows: landmarks (or the features of a reference image);
// columns: the features observed now.
struct MatchInput {
  cv::Mat landmark_desc;  // n x D, CV_32F, row i = landmark i's descriptor
  cv::Mat feature_desc;   // m x D, CV_32F
  // Spatial information, needed by the hungarian matcher only (empty vectors: none):
  std::vector<Eigen::Vector2d> predicted_px;        // n, landmark i's predicted projection
  std::vector<Eigen::Matrix2d> innovation_cov_px2;  // n, its 2x2 innovation covariance (px^2)
  std::vector<Eigen::Vector2d> feature_px;          // m, feature j's image position
  // Laplacian signs (+1, -1, 0 = unknown); empty = all unknown.
  std::vector<int> landmark_sign;  // n
  std::vector<int> feature_sign;   // m
};

enum class GateStatus : std::uint8_t {
  Allowed = 0,
  OutsideGate = 1,   // squared Mahalanobis distance beyond match_gate_chi2
  SignMismatch = 2,  // Laplacian signs differ
};

struct Match {
  int landmark = -1;
  int feature = -1;
  double cost = 0.0;       // the matcher's cost c(i, j)
  double desc_dist = 0.0;  // d(i, j)
  double mahal2 = 0.0;     // m(i, j); NaN when the input has no spatial information
};

// Everything one matching step computed, kept for the GUI (heat map of `cost`, lines drawn
// per pair: matched, new candidate, unmatched landmark, gated out) and for evaluation.
struct MatchResult {
  std::string matcher;
  int landmarks = 0;  // n
  int features = 0;   // m
  // n x m, row-major: the matcher's cost, +inf where gated out (and, for the descriptor-only
  // matchers, w_desc * d everywhere the sign test allows).
  CostMatrix cost;
  CostMatrix desc_dist;  // n x m descriptor distances, every pair
  CostMatrix mahal2;     // n x m squared Mahalanobis distances; 0 x 0 without spatial input
  std::vector<GateStatus> gate;  // n * m, row-major, why a pair is forbidden
  std::vector<Match> matches;    // in increasing landmark order
  std::vector<int> landmark_to_feature;  // n, -1 = unmatched (landmark unseen)
  // m, -1 = unmatched (a new landmark candidate). For nn / ratio several landmarks may take
  // the same feature: this keeps the one of lowest cost (ties: lowest landmark index), and
  // `matches` lists all of them.
  std::vector<int> feature_to_landmark;
  double total_cost = 0.0;        // the assignment's objective (Hungarian matchers), else the
                                  // sum of the matched costs
  double nonmatch_cost = 0.0;     // the match_nonmatch_cost used
  int components = 0;             // connected components the assignment was split into

  GateStatus gateAt(int i, int j) const {
    return gate[static_cast<std::size_t>(i) * static_cast<std::size_t>(features) +
                static_cast<std::size_t>(j)];
  }
  bool featureIsNewCandidate(int j) const {
    return feature_to_landmark[static_cast<std::size_t>(j)] < 0;
  }
  bool landmarkUnmatched(int i) const {
    return landmark_to_feature[static_cast<std::size_t>(i)] < 0;
  }
};

// The matcher names, as accepted by match_matcher and `monoscope-cli match --matcher`.
const std::vector<std::string>& matcherNames();

// Runs the matcher o.match_matcher. Throws Error on malformed input (sizes, descriptor types,
// non-finite positions, a covariance that is not symmetric positive definite, missing spatial
// input for the hungarian matcher) naming the offending landmark or feature.
MatchResult matchFeatures(const MatchInput& in, const MatchOptions& o);

// Pairwise L2 distances between descriptor rows (normalised first if asked), n x m.
CostMatrix descriptorDistances(const cv::Mat& a, const cv::Mat& b, bool normalize);

}  // namespace monoscope
