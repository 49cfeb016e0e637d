// Evaluation of SLAM runs: landmark errors against the truth and the camera logs' reference
// landmarks (slam_evaluation.h).
#include "monoscope/slam_evaluation.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "monoscope/evaluation.h"
#include "monoscope/slam_refine.h"

namespace monoscope {

std::vector<double> landmarkErrors(const std::vector<SlamLandmark>& est, const LandmarkMap& truth,
                                   double rotation_rad, const Eigen::Vector2d& translation_m) {
  std::vector<double> e;
  for (const auto& l : est) {
    const Landmark* t = truth.find(l.id);
    if (!t) continue;
    const Pose2 a = applySe2(Pose2(l.mean.x(), l.mean.y(), 0.0), rotation_rad, translation_m);
    e.push_back(std::hypot(a.x - t->position.x(), a.y - t->position.y()));
  }
  return e;
}

std::vector<double> landmarkErrorsNearest(const std::vector<SlamLandmark>& est,
                                          const LandmarkMap& truth, double rotation_rad,
                                          const Eigen::Vector2d& translation_m) {
  std::vector<double> e;
  for (const auto& l : est) {
    const Pose2 a = applySe2(Pose2(l.mean.x(), l.mean.y(), 0.0), rotation_rad, translation_m);
    double best = std::numeric_limits<double>::infinity();
    for (const Landmark& t : truth.landmarks)
      best = std::min(best, std::hypot(a.x - t.position.x(), a.y - t.position.y()));
    if (std::isfinite(best)) e.push_back(best);
  }
  return e;
}

void SlamFeatureTracks::add(const Pose2& truth, const std::vector<SlamPair>& pairs) {
  for (const SlamPair& p : pairs) {
    if (p.landmark_id < 0) continue;
    const auto id = static_cast<std::size_t>(p.landmark_id);
    if (byId_.size() <= id) byId_.resize(id + 1);
    byId_[id].push_back({truth, p.measured_px});
  }
}

namespace {
// Least-squares intersection of rays (c_k, unit r_k): sum (I - r r^T)(p - c) = 0.
bool intersectRays(const std::vector<Eigen::Vector3d>& c, const std::vector<Eigen::Vector3d>& r,
                   const std::vector<std::uint8_t>& use, Eigen::Vector3d* p) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (!use[k]) continue;
    const Eigen::Matrix3d Q = Eigen::Matrix3d::Identity() - r[k] * r[k].transpose();
    A += Q;
    b += Q * c[k];
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv(2) > 1e-9 * std::max(1.0, sv(0)))) return false;
  *p = svd.solve(b);
  return p->allFinite();
}
}  // namespace

std::vector<SlamLandmark> SlamFeatureTracks::triangulate(const PinholeCamera& cam,
                                                         const CameraMount& mount, int min_obs,
                                                         double min_parallax_rad,
                                                         double max_reproj_px) const {
  std::vector<SlamLandmark> out;
  for (std::size_t id = 0; id < byId_.size(); ++id) {
    const auto& obs = byId_[id];
    if (static_cast<int>(obs.size()) < min_obs) continue;
    std::vector<Eigen::Vector3d> c, r;
    for (const Obs& o : obs) {
      c.push_back(mount.centre(o.pose));
      r.push_back(mount.directionToWorld(o.pose, cam.unproject(o.uv)).normalized());
    }
    // Drop the worst observation while one reprojects beyond max_reproj_px.
    std::vector<std::uint8_t> use(obs.size(), 1);
    Eigen::Vector3d p;
    int kept = static_cast<int>(obs.size());
    bool ok = false;
    while (kept >= min_obs && intersectRays(c, r, use, &p)) {
      double worst = -1.0;
      std::size_t wk = 0;
      for (std::size_t k = 0; k < obs.size(); ++k) {
        if (!use[k]) continue;
        Eigen::Vector2d uv;
        const double err = projectWorldPoint(cam, mount, obs[k].pose, p, &uv)
                               ? (uv - obs[k].uv).norm()
                               : std::numeric_limits<double>::infinity();
        if (err > worst) {
          worst = err;
          wk = k;
        }
      }
      if (worst <= max_reproj_px) {
        ok = true;
        break;
      }
      use[wk] = 0;
      --kept;
    }
    if (!ok) continue;
    double maxAngle = 0.0;
    for (std::size_t a = 0; a < obs.size(); ++a)
      for (std::size_t b = a + 1; b < obs.size(); ++b)
        if (use[a] && use[b])
          maxAngle = std::max(maxAngle, std::acos(std::clamp(r[a].dot(r[b]), -1.0, 1.0)));
    if (maxAngle < min_parallax_rad) continue;
    SlamLandmark l;
    l.id = static_cast<int>(id);
    l.mean = p;
    l.cov.setZero();
    l.observations = kept;
    out.push_back(l);
  }
  return out;
}

std::vector<SlamLandmark> SlamFeatureTracks::castToScene(const PinholeCamera& cam,
                                                         const CameraMount& mount,
                                                         const CastFn& cast, int min_hits) const {
  std::vector<SlamLandmark> out;
  std::vector<double> xs, ys, zs;
  for (std::size_t id = 0; id < byId_.size(); ++id) {
    xs.clear();
    ys.clear();
    zs.clear();
    for (const Obs& o : byId_[id]) {
      Eigen::Vector3d hit;
      if (!cast(mount.centre(o.pose), mount.directionToWorld(o.pose, cam.unproject(o.uv)), &hit))
        continue;
      xs.push_back(hit.x());
      ys.push_back(hit.y());
      zs.push_back(hit.z());
    }
    if (static_cast<int>(xs.size()) < min_hits || xs.empty()) continue;
    auto med = [](std::vector<double>& v) {
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    SlamLandmark l;
    l.id = static_cast<int>(id);
    l.mean = Eigen::Vector3d(med(xs), med(ys), med(zs));
    l.cov.setZero();
    l.observations = static_cast<int>(xs.size());
    out.push_back(l);
  }
  return out;
}

std::vector<double> landmarkErrors3d(const std::vector<SlamLandmark>& est,
                                     const std::vector<SlamLandmark>& reference,
                                     double rotation_rad, const Eigen::Vector2d& translation_m) {
  std::vector<const SlamLandmark*> byId;
  for (const auto& l : reference) {
    if (l.id < 0) continue;
    if (byId.size() <= static_cast<std::size_t>(l.id)) byId.resize(static_cast<std::size_t>(l.id) + 1);
    byId[static_cast<std::size_t>(l.id)] = &l;
  }
  std::vector<double> e;
  for (const auto& l : est) {
    if (l.id < 0 || static_cast<std::size_t>(l.id) >= byId.size() || !byId[static_cast<std::size_t>(l.id)])
      continue;
    const Pose2 a = applySe2(Pose2(l.mean.x(), l.mean.y(), 0.0), rotation_rad, translation_m);
    const Eigen::Vector3d d = Eigen::Vector3d(a.x, a.y, l.mean.z()) - byId[static_cast<std::size_t>(l.id)]->mean;
    e.push_back(d.norm());
  }
  return e;
}

double medianOf(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

SlamRunEvaluation evaluateSlamRun(const Dataset& d, const SlamRunSummary& run,
                                  const SlamEvaluationInputs& in, const EvaluationOptions& eo) {
  SlamRunEvaluation r;
  const auto& gt = d.groundTruthTrack();
  r.best = evaluateTrajectory(gt, run.best_path, eo);
  r.mean = evaluateTrajectory(gt, run.mean_track, eo);
  const EvaluationResult& eb = r.best;
  if (in.camera && d.camera()) {
    if (in.tracks) {
      if (in.cast) {
        r.reference = SlamRunEvaluation::Reference::SceneCast;
        r.reference_map = in.tracks->castToScene(*d.camera(), d.mount(), in.cast);
      } else {
        r.reference = SlamRunEvaluation::Reference::Triangulated;
        r.reference_map = in.tracks->triangulate(*d.camera(), d.mount());
      }
    }
    const auto& ref = r.reference_map;
    r.map_errors_m = landmarkErrors3d(run.map, ref, eb.align_rotation_rad, eb.align_translation_m);
    if (run.refined) {
      r.refined = evaluateTrajectory(gt, run.refined->path, eo);
      r.refined_map_errors_m = landmarkErrors3d(run.refined->map, ref, r.refined->align_rotation_rad,
                                                r.refined->align_translation_m);
    }
    if (run.smoothed) {
      r.smoothed = evaluateTrajectory(gt, run.smoothed->path, eo);
      r.smoothed_map_errors_m = landmarkErrors3d(
          run.smoothed->map, ref, r.smoothed->align_rotation_rad, r.smoothed->align_translation_m);
    }
  } else if (d.landmarks()) {
    r.reference = SlamRunEvaluation::Reference::TrueMap;
    const LandmarkMap& truth = *d.landmarks();
    auto errors = [&](const std::vector<SlamLandmark>& map, const EvaluationResult& e) {
      return in.ids_dropped
                 ? landmarkErrorsNearest(map, truth, e.align_rotation_rad, e.align_translation_m)
                 : landmarkErrors(map, truth, e.align_rotation_rad, e.align_translation_m);
    };
    r.map_errors_m = errors(run.map, eb);
    if (run.smoothed) {
      r.smoothed = evaluateTrajectory(gt, run.smoothed->path, eo);
      r.smoothed_map_errors_m = errors(run.smoothed->map, *r.smoothed);
    }
  }
  return r;
}

}  // namespace monoscope
