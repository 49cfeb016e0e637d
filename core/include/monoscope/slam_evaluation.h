// Evaluation of SLAM runs against ground truth (the evaluation room; estimators never include
// it): landmark errors after an SE(2) alignment, and the camera logs' reference landmarks.
//
//   ATE of a path: evaluateTrajectory (evaluation.h); its alignment then aligns the map:
//   std::vector<double> e = landmarkErrors(map, *dataset.landmarks(), rot, trans);
//   SlamFeatureTracks tracks;  tracks.add(truePose, frame.pairs);   // per frame
//   auto ref = tracks.castToScene(cam, mount, cast);                 // or triangulate()
//   std::vector<double> e3 = landmarkErrors3d(map, ref, rot, trans);
//   SlamRunEvaluation ev = evaluateSlamRun(dataset, runSummary, inputs, evalOptions);  // all
#pragma once

#include <functional>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "monoscope/camera.h"
#include "monoscope/dataset.h"
#include "monoscope/evaluation.h"
#include "monoscope/geometry.h"
#include "monoscope/slam_map.h"
#include "monoscope/slam_result.h"

namespace monoscope {

// Landmark errors of an estimated map against the true one, after the SE(2) transform
// (rotation, translation) est -> truth; ids matched. Returns per-landmark errors (m).
std::vector<double> landmarkErrors(const std::vector<SlamLandmark>& est, const LandmarkMap& truth,
                                   double rotation_rad, const Eigen::Vector2d& translation_m);
// The same without ids (ids dropped): each estimated landmark's distance to the nearest true one.
std::vector<double> landmarkErrorsNearest(const std::vector<SlamLandmark>& est,
                                          const LandmarkMap& truth, double rotation_rad,
                                          const Eigen::Vector2d& translation_m);

// Camera logs: the reference position of each landmark, triangulated from the features it was
// matched with (every SlamPair of the run, the first sighting included) seen from the GROUND-
// TRUTH poses: the least-squares intersection of the rays (undistorted, through the mount);
// observations reprojecting more than max_reproj_px from that point are dropped and it is
// triangulated again. Kept when at least min_obs observations remain and their rays span at
// least min_parallax_rad. What the filter should have found given its own associations.
class SlamFeatureTracks {
 public:
  // Adds the pairs of one frame seen from the true pose.
  void add(const Pose2& truth, const std::vector<SlamPair>& pairs);
  std::vector<SlamLandmark> triangulate(const PinholeCamera& cam, const CameraMount& mount,
                                        int min_obs = 3, double min_parallax_rad = 0.05,
                                        double max_reproj_px = 3.0) const;
  // With the scene known (the simulator): each observation's ray from the true pose is cast
  // into it (cast returns false when it hits nothing); the reference is the per-axis median of
  // the hits of a track with at least min_hits of them. Exact up to the feature's image noise.
  using CastFn = std::function<bool(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                    Eigen::Vector3d* hit)>;
  std::vector<SlamLandmark> castToScene(const PinholeCamera& cam, const CameraMount& mount,
                                        const CastFn& cast, int min_hits = 2) const;

 private:
  struct Obs {
    Pose2 pose;
    Eigen::Vector2d uv;
  };
  std::vector<std::vector<Obs>> byId_;
};

// 3-D landmark errors against references (ids matched) after the SE(2) transform est -> truth
// (rotation about z, translation in x and y; z unchanged).
std::vector<double> landmarkErrors3d(const std::vector<SlamLandmark>& est,
                                     const std::vector<SlamLandmark>& reference,
                                     double rotation_rad, const Eigen::Vector2d& translation_m);

// A whole run against the log's ground truth: what `monoscope-cli slam` prints and the tests
// check. The landmark errors are in map order, of the landmarks with a reference.
struct SlamEvaluationInputs {
  bool camera = false;        // a camera log: references from the run's feature tracks
  const SlamFeatureTracks* tracks = nullptr;  // camera logs: every frame's pairs (add())
  SlamFeatureTracks::CastFn cast;  // camera logs: cast into the known scene; empty = triangulate
  bool ids_dropped = false;   // bearing logs with slam_association = hungarian: nearest landmark
};
struct SlamRunEvaluation {
  EvaluationResult best, mean;        // the best particle's path, the weighted-mean track
  std::optional<EvaluationResult> refined, smoothed;
  enum class Reference { None, TrueMap, SceneCast, Triangulated } reference = Reference::None;
  std::vector<SlamLandmark> reference_map;  // camera logs: the reference landmarks
  std::vector<double> map_errors_m, refined_map_errors_m, smoothed_map_errors_m;
};
// Throws Error when the log has no ground truth (evaluateTrajectory's rule). Without a camera
// reference or a landmark map only the trajectories are evaluated.
SlamRunEvaluation evaluateSlamRun(const Dataset& d, const SlamRunSummary& run,
                                  const SlamEvaluationInputs& in, const EvaluationOptions& eo = {});
// The median of v (NaN when empty).
double medianOf(std::vector<double> v);

}  // namespace monoscope
