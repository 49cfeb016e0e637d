// The simulator's log writer: a whole synthetic log in the native format (simulator.h).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>

#include <opencv2/imgcodecs.hpp>

#include "monoscope/atomic_file.h"
#include "monoscope/error.h"
#include "monoscope/parallel.h"
#include "monoscope/simulator.h"

namespace monoscope {

namespace fs = std::filesystem;

SimulatedLog simulateLog(const SimulatorOptions& o, const std::string& outDir,
                         const ProgressFn& progress) {
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  const SimWorld world = makeWorld(o);
  const PinholeCamera cam = simulatorCamera(o);
  const CameraMount mount = simulatorMount(o);
  // The odometry follows the planned path; the truth is kidnapped (see the top).
  const std::vector<Pose2> planned = makeTrajectory(o);
  const std::vector<Pose2> odo = makeOdometry(o, planned);
  const std::vector<Pose2> truth = kidnapTrajectory(o, planned);
  if (o.sim_kidnap_frame >= 0) {
    const long bad = firstPoseOutsideFreeSpace(world, truth, 0.15);
    if (bad >= 0)
      throw Error("parameters 'sim_kidnap_dx_m', 'sim_kidnap_dy_m', 'sim_kidnap_dbeta_rad': the "
                  "kidnapped path leaves the free space (or comes within 0.15 m of a wall) at "
                  "frame " + std::to_string(bad) + " (x " + std::to_string(truth[static_cast<std::size_t>(bad)].x) +
                  ", y " + std::to_string(truth[static_cast<std::size_t>(bad)].y) + ")");
  }
  SurfMapStats surfStats;
  const LandmarkMap map = o.sim_surf_map ? makeSurfLandmarkMap(o, world, truth, &surfStats)
                                         : makeLandmarks(o, world);
  const SimRenderer renderer(world, cam, mount);

  std::error_code ec;
  fs::create_directories(fs::path(outDir) / "images", ec);
  if (!fs::is_directory(fs::path(outDir) / "images"))
    throw Error(outDir + ": cannot create the log folder");

  auto ds = std::make_unique<MemoryDataset>();
  ds->info_.name = "simulated " + o.sim_trajectory + " (seed " + std::to_string(o.seed) + ")";
  ds->info_.format = "native";
  ds->camera_ = cam;
  ds->mount_ = mount;
  BearingSensor bs;
  bs.fov_half_rad = std::atan((0.5 * cam.width) / cam.fx);
  bs.forward_m = mount.forward_m;
  bs.yaw_rad = mount.yaw_rad;
  if (o.sim_bearings) ds->bearing_sensor = bs;
  ds->landmark_map = map;
  const std::size_t n = truth.size();
  ds->frames.resize(n);
  const Rng base(o.seed);
  const Rng noiseBase = base.split(0x1a6e);
  Rng bearingRng = base.split(0xbea7);

  // Frames, bearings (sequential: one stream), then images (parallel, per-frame streams).
  SimulatedLog out;
  out.dir = outDir;
  for (std::size_t k = 0; k < n; ++k) {
    Frame& f = ds->frames[k];
    f.t = static_cast<double>(k) / o.sim_frame_rate_hz;
    f.odometry = odo[k];
    f.ground_truth = truth[k];
    char name[32];
    std::snprintf(name, sizeof name, "images/%06zu.png", k);
    f.image_path = (fs::path(outDir) / name).string();
    ds->ground_truth_track.push_back({f.t, truth[k]});
    if (!o.sim_bearings) continue;
    const Eigen::Vector3d C = mount.centre(truth[k]);
    for (const Landmark& l : map.landmarks) {
      Eigen::Vector2d uv;
      if (!projectWorldPoint(cam, mount, truth[k], l.position, &uv) || !cam.inImage(uv, 1.0))
        continue;
      const Eigen::Vector2d d = l.position.head<2>() - C.head<2>();
      const double dist = d.norm();
      if (dist < 1e-6 || renderer.wallDistance2d(C.head<2>(), d / dist) < dist - 1e-3) continue;
      BearingObservation b;
      b.t = f.t;
      b.landmark_id = l.id;
      b.bearing_rad = wrapPi(bs.bearing(truth[k], l.position.head<2>()) +
                             bearingRng.gaussian(o.sim_bearing_noise_rad));
      b.range_ref_m = dist;
      f.bearings.push_back(b);
      ++out.bearings;
    }
  }

  // Images in parallel; after a failure or a cancel, the frames not yet started are skipped.
  std::atomic<std::size_t> done{0};
  std::atomic<bool> cancelled{false};
  std::mutex errMutex, progressMutex;
  std::string error;
  const std::vector<int> pngParams = {cv::IMWRITE_PNG_COMPRESSION, 1};
  parallelFor(n, o.sim_threads, [&](std::size_t k) {
    if (cancelled.load()) return;
    try {
      const cv::Mat img = renderer.render(truth[k], o.sim_image_noise, &noiseBase, k);
      if (!cv::imwrite(ds->frames[k].image_path, img, pngParams))
        throw Error(ds->frames[k].image_path + ": cannot write image");
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(errMutex);
      if (error.empty()) error = e.what();
      cancelled = true;
      return;
    }
    const std::size_t d = ++done;
    if (progress) {
      std::lock_guard<std::mutex> lock(progressMutex);
      if (!cancelled.load() && !progress(d, n)) cancelled = true;
    }
  });
  if (!error.empty()) throw Error(error);
  if (cancelled.load()) throw Error("simulation cancelled");

  ds->finalize();
  writeNativeLog(*ds, outDir);
  writeFileAtomic((fs::path(outDir) / "simulator.txt").string(),
                  "# the simulator options that made this log (monoscope simulator version " +
                      std::to_string(kSimulatorVersion) + ")\n" + o.canonical() +
                      "texture_source=" + world.texture_source + "\n");
  out.frames = n;
  out.landmarks = map.size();
  if (o.sim_surf_map)
    out.notes.push_back("SURF landmark map: " + std::to_string(surfStats.landmarks) +
                        " landmarks from " + std::to_string(surfStats.views) + " views (" +
                        std::to_string(surfStats.keypoints) + " keypoints, " +
                        std::to_string(surfStats.wall_hits) + " on walls)");
  out.texture_source = world.texture_source;
  if (world.texture_source == "procedural")
    out.notes.push_back("no photographs in " + o.texture_dir +
                        ": procedural textures were used (install opencv-doc for photographs)");
  return out;
}

}  // namespace monoscope
