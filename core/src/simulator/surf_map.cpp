// The simulator's SURF landmark map (simulator.h, "SURF LANDMARK MAP").
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "monoscope/error.h"
#include "monoscope/simulator.h"

namespace monoscope {

namespace {

// A landmark under construction: sums of its hits.
struct Cluster {
  Eigen::Vector3d pos_sum = Eigen::Vector3d::Zero();
  std::vector<double> desc_sum;
  int hits = 0;
  int views = 0;
  long last_view = -1;
  int sign = 0;
  Eigen::Vector3d mean() const { return pos_sum / hits; }
};

// Grid cells of the merge radius, hashed; a hit is compared with the 27 cells around it.
struct CellKey {
  std::int64_t x, y, z;
  bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct CellHash {
  std::size_t operator()(const CellKey& k) const {
    std::uint64_t h = static_cast<std::uint64_t>(k.x) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<std::uint64_t>(k.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= static_cast<std::uint64_t>(k.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h);
  }
};

}  // namespace

LandmarkMap makeSurfLandmarkMap(const SimulatorOptions& o, const SimWorld& w,
                                const std::vector<Pose2>& truth, SurfMapStats* stats) {
  SurfOptions so = o.surf;
  so.surf_upright = true;  // the simulated camera never rolls
  const SurfExtractor surf(so);
  const PinholeCamera cam = simulatorCamera(o);
  const CameraMount mount = simulatorMount(o);
  const SimRenderer renderer(w, cam, mount);
  const Rng noiseBase = Rng(o.seed).split(0x5a4f);  // not the log's image noise stream
  const double r = o.sim_surf_map_merge_m;
  auto cellOf = [r](const Eigen::Vector3d& p) {
    return CellKey{static_cast<std::int64_t>(std::floor(p.x() / r)),
                   static_cast<std::int64_t>(std::floor(p.y() / r)),
                   static_cast<std::int64_t>(std::floor(p.z() / r))};
  };
  std::vector<Cluster> clusters;
  std::unordered_map<CellKey, std::vector<std::size_t>, CellHash> grid;
  SurfMapStats st;
  const auto every = static_cast<std::size_t>(o.sim_surf_map_every);
  for (std::size_t k = 0; k < truth.size(); k += every) {
    // Half way to the next frame (not across a kidnapping jump): no view is a log frame's pose.
    Pose2 pose = truth[k];
    if (k + 1 < truth.size() &&
        std::hypot(truth[k + 1].x - pose.x, truth[k + 1].y - pose.y) < 0.5)
      pose = Pose2(0.5 * (pose.x + truth[k + 1].x), 0.5 * (pose.y + truth[k + 1].y),
                   wrapTwoPi(pose.beta + 0.5 * wrapPi(truth[k + 1].beta - pose.beta)));
    const cv::Mat img = renderer.render(pose, o.sim_image_noise, &noiseBase, k);
    const FeatureSet fs = surf.extract(img);
    ++st.views;
    st.keypoints += fs.keypoints.size();
    const Eigen::Vector3d C = mount.centre(pose);
    for (std::size_t j = 0; j < fs.keypoints.size(); ++j) {
      const cv::KeyPoint& kp = fs.keypoints[j];
      const Eigen::Vector3d ray = cam.unproject(Eigen::Vector2d(kp.pt.x, kp.pt.y));
      Eigen::Vector3d hit;
      if (!castRayToWalls(w, C, mount.directionToWorld(pose, ray), &hit)) continue;
      ++st.wall_hits;
      // The nearest cluster of the same sign within the merge radius.
      const CellKey c = cellOf(hit);
      long best = -1;
      double bestD = r;
      for (std::int64_t dx = -1; dx <= 1; ++dx)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
          for (std::int64_t dz = -1; dz <= 1; ++dz) {
            const auto it = grid.find({c.x + dx, c.y + dy, c.z + dz});
            if (it == grid.end()) continue;
            for (std::size_t q : it->second) {
              if (clusters[q].sign != kp.class_id) continue;
              const double d = (clusters[q].mean() - hit).norm();
              if (d < bestD) {
                bestD = d;
                best = static_cast<long>(q);
              }
            }
          }
      if (best < 0) {
        best = static_cast<long>(clusters.size());
        Cluster nc;
        nc.sign = kp.class_id;
        nc.desc_sum.assign(static_cast<std::size_t>(fs.descriptors.cols), 0.0);
        clusters.push_back(std::move(nc));
        grid[c].push_back(static_cast<std::size_t>(best));
      }
      // The cluster stays in the cell of its first hit; its mean moves by well under r.
      Cluster& cl = clusters[static_cast<std::size_t>(best)];
      cl.pos_sum += hit;
      ++cl.hits;
      if (cl.last_view != static_cast<long>(k)) {
        ++cl.views;
        cl.last_view = static_cast<long>(k);
      }
      const float* d = fs.descriptors.ptr<float>(static_cast<int>(j));
      for (std::size_t i = 0; i < cl.desc_sum.size(); ++i) cl.desc_sum[i] += d[i];
    }
  }
  LandmarkMap map;
  map.descriptor_type = so.surf_extended ? "usurf128" : "usurf64";
  for (const Cluster& cl : clusters) {
    if (cl.views < o.sim_surf_map_min_views) continue;
    Landmark l;
    l.id = static_cast<int>(map.landmarks.size());
    l.position = cl.mean();
    l.sign = cl.sign;
    double n2 = 0.0;
    for (double v : cl.desc_sum) n2 += v * v;
    const double inv = n2 > 0.0 ? 1.0 / std::sqrt(n2) : 0.0;
    for (double v : cl.desc_sum) l.descriptor.push_back(static_cast<float>(v * inv));
    map.landmarks.push_back(std::move(l));
  }
  st.landmarks = map.landmarks.size();
  if (stats) *stats = st;
  return map;
}

}  // namespace monoscope
