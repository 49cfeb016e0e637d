// Monoscope: measuring matchers against true correspondences (precision and recall), on image
// pairs related by a known homography (the Oxford pairs) and on simulated sequences.
//
//   ImageFeatures a = extractImageFeatures("img1.ppm", "sift", 1000, params);
//   ImageFeatures b = extractImageFeatures("img3.ppm", "sift", 1000, params);
//   PairInput in = makePairInput(a, b, readHomographyMatrix("H1to3p"), PairEvalOptions{});
//   MatchResult r = matchFeatures(in.input, matchOptions);
//   MatchScore s = scoreMatches(r, in.landmark_px, featurePx, H, 3.0);  // B's keypoint positions
//
// The filter's prediction is simulated (the true position plus seeded Gaussian noise), and the
// baselines see exactly the same landmarks. docs/matching.md ("Evaluation") defines the truth,
// the prediction and the scores, and gives the figures; `monoscope-cli match` reproduces them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "monoscope/matching.h"
#include "monoscope/simulator.h"

namespace monoscope {

// Reads a 3x3 homography: nine numbers, whitespace separated (Oxford's H1to2p format).
// Throws Error naming the file (and line) when it is missing or malformed.
Eigen::Matrix3d readHomographyMatrix(const std::string& path);

// Maps an image point through H (homogeneous division). NaN when it maps to infinity.
Eigen::Vector2d applyHomography(const Eigen::Matrix3d& H, const Eigen::Vector2d& x);

struct MatchScore {
  int returned = 0;  // matches returned by the matcher
  int correct = 0;   // of which truly corresponding
  int possible = 0;  // landmarks with at least one true correspondence
  double precision = 0.0;  // correct / returned (0 when nothing is returned)
  double recall = 0.0;     // correct / possible (0 when nothing is possible)
};

// Scores `r` (landmark i at landmark_px[i] in image A, feature j at feature_px[j] in B).
MatchScore scoreMatches(const MatchResult& r, const std::vector<Eigen::Vector2d>& landmark_px,
                        const std::vector<Eigen::Vector2d>& feature_px, const Eigen::Matrix3d& H,
                        double tolerance_px);

// The same with each landmark's true position in image B given directly (non-finite: the
// landmark is not visible in B, so it has no true correspondence).
MatchScore scoreMatchesAt(const MatchResult& r, const std::vector<Eigen::Vector2d>& true_px,
                          const std::vector<Eigen::Vector2d>& feature_px, double tolerance_px);

// Keypoints and descriptors of one image.
struct ImageFeatures {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  // CV_32F rows
  cv::Size image_size;
  std::string extractor;  // e.g. "opencv-sift"
};

// OpenCV's SIFT (features2d) on the grey image at `path`, keeping at most max_features.
// SIFT emits one keypoint per dominant orientation, so about a fifth of its keypoints share
// their location with another; a landmark is one physical point, so with one_per_location
// only the strongest response per location is kept (ties: the first). Throws Error when the
// image cannot be read.
ImageFeatures extractSiftFeatures(const std::string& path, int max_features,
                                  bool one_per_location = true);

// The same for any extractor of features.h: "sift" is the function above; "surf" and "usurf"
// are the project's SURF (surf_* parameters from `p`, surf_max_keypoints = max_features), whose
// keypoints carry the Laplacian sign in class_id (then used by the matchers' sign test).
// Binary descriptors (orb, akaze) are refused: the matchers take L2 descriptors.
ImageFeatures extractImageFeatures(const std::string& path, const std::string& extractor,
                                   int max_features, const ParamSet& p,
                                   bool one_per_location = true);

// The same on an 8-bit grey image in memory (e.g. a simulator frame).
ImageFeatures extractImageFeatures(const cv::Mat& grey, const std::string& extractor,
                                   int max_features, const ParamSet& p,
                                   bool one_per_location = true);

struct PairEvalOptions {
  double sigma_px = 5.0;       // standard deviation of the prediction noise, each axis
  double meas_sigma_px = 1.0;  // feature localisation noise added to the innovation covariance
  double tolerance_px = 3.0;   // truth threshold
  std::uint64_t seed = 42;
};

// The matcher input for an image pair: landmarks = A's features predicted inside B, features =
// B's. landmark_index[k] is the keypoint of A behind landmark k.
struct PairInput {
  MatchInput input;
  std::vector<int> landmark_index;
  std::vector<Eigen::Vector2d> landmark_px;  // positions in image A
};
// H may be the identity when unknown (consecutive video frames); then the truth is unknown.
PairInput makePairInput(const ImageFeatures& a, const ImageFeatures& b, const Eigen::Matrix3d& H,
                        const PairEvalOptions& o);

// ---- Synthetic sequences (simulator.h): truth from the simulator's known geometry ----
//
// How a filter matches (localization.h, associateFeatures): the map side is a set of landmarks,
// each a 3-D point with the descriptor stored when it was first seen; the filter predicts each
// landmark's projection from its pose estimate and the innovation covariance through the
// projection Jacobian. Here, for frames a and b = a + gap of a simulated log:
// * landmarks: the features of frame a, each back-projected to its TRUE 3-D point (the ray
//   through the keypoint, intersected with the simulator's walls and floor; keypoints on the
//   ceiling are dropped), with frame a's descriptor;
// * truth: the landmark's projection into frame b from the ground-truth pose, when the point is
//   not hidden by a wall there; feature j of frame b is its true correspondence when within
//   tolerance_px;
// * prediction: the filter's pose estimate at a is the true pose perturbed by a draw of
//   N(0, diag(pose_sigma_xy_m^2, pose_sigma_xy_m^2, pose_sigma_rad^2)) (Rng from seed, split per
//   pair); it is carried to b by the noisy ODOMETRY step from a to b. The predicted pixel is the
//   projection from that pose; the innovation covariance is J P J^T + meas_sigma_px^2 I, with
//   J = d(u, v) / d(x, y, beta) (projectWorldPoint) and P the stated pose covariance.
//   Landmarks predicted outside frame b are not offered (as on the Oxford pairs).
struct SimPairEvalOptions {
  int gap = 1;                   // frames between a and b
  int stride = 1;                // a = 0, stride, 2 stride, ... while a + gap < frames
  double pose_sigma_xy_m = 0.05;  // stated (and drawn) pose uncertainty, each axis
  double pose_sigma_rad = 0.02;
  double meas_sigma_px = 1.0;
  double tolerance_px = 3.0;
  std::string extractor = "surf";  // sift, surf, usurf
  int max_features = 1000;
  std::uint64_t seed = 42;
};

struct SimPair {
  int frame_a = 0, frame_b = 0;
  MatchInput input;
  std::vector<Eigen::Vector2d> true_px;  // per landmark: true position in b, NaN when hidden
};

// Renders the frames of the simulated log `so` in memory (the simulator's world, trajectory,
// odometry, camera, mount and renderer, image noise from Rng(so.seed)) and builds the pairs.
// `p` supplies the surf_* parameters. Throws Error on bad options.
std::vector<SimPair> makeSimulatedPairs(const SimulatorOptions& so, const SimPairEvalOptions& o,
                                        const ParamSet& p);

// Sums of returned, correct and possible over all pairs, then precision and recall.
MatchScore scoreSimulatedPairs(const std::vector<SimPair>& pairs, const MatchOptions& mo,
                               double tolerance_px);

}  // namespace monoscope
