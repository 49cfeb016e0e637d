// Monoscope: the simulator. Synthetic logs with ground truth, in the native format.
//
//   SimulatorOptions o = SimulatorOptions::fromParams(params);  // the sim_* parameters below
//   std::string why;
//   if (!o.IsValid(&why)) ...;
//   SimulatedLog log = simulateLog(o, "out/loop", progress);   // images/ + the native files
//
// simulateLog builds the world (makeWorld: textured walls of a loop, figure-eight or corridor),
// the planned path (makeTrajectory), its odometry (makeOdometry: a rotation bias and the motion
// model's noise), the true path (kidnapTrajectory), the landmarks (makeLandmarks, or
// makeSurfLandmarkMap for camera logs), and renders every frame by ray casting (SimRenderer) on
// sim_threads threads. The same options and seed give the same files, bit for bit, whatever the
// thread count. ensureDemoLog generates the app's default log once and caches it.
// docs/simulator.md describes the world, the renderer, the odometry, kidnapping and the SURF map.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "monoscope/camera.h"
#include "monoscope/dataset.h"
#include "monoscope/features.h"
#include "monoscope/geometry.h"
#include "monoscope/motion.h"
#include "monoscope/params.h"
#include "monoscope/rng.h"

#define MONOSCOPE_SIMULATOR_PARAMS(REAL, INT, BOOL, CHOICE)                                      \
  CHOICE(sim_trajectory, "loop", "loop|figure8|corridor",                                          \
         "Simulator: the world and path (loop = room with a pillar, figure8 = room with two "     \
         "pillars, corridor = there and back)")                                                   \
  INT(sim_frames, 300, 2, 100000, "", "Simulator: number of frames")                              \
  REAL(sim_speed_mps, 0.3, 0.01, 5.0, "m/s", "Simulator: robot speed along the path")            \
  REAL(sim_frame_rate_hz, 5.0, 0.1, 100.0, "Hz", "Simulator: frame rate")                       \
  INT(sim_width, 640, 16, 4096, "px", "Simulator: image width")                                  \
  INT(sim_height, 480, 16, 4096, "px", "Simulator: image height")                                \
  REAL(sim_hfov_rad, 1.0, 0.2, 2.5, "rad", "Simulator: horizontal field of view (full angle)")  \
  REAL(sim_k1, 0.0, -1.0, 1.0, "", "Simulator: the camera's radial distortion k1")              \
  REAL(sim_camera_height_m, 0.5, 0.05, 2.0, "m", "Simulator: camera height above the floor")    \
  REAL(sim_camera_pitch_rad, 0.0, -0.6, 0.6, "rad",                                              \
       "Simulator: camera pitch (> 0 looks up)")                                                  \
  REAL(sim_camera_forward_m, 0.0, -1.0, 1.0, "m",                                                \
       "Simulator: camera ahead of the robot's centre")                                          \
  REAL(sim_wall_height_m, 2.5, 0.5, 10.0, "m", "Simulator: wall height")                        \
  BOOL(sim_floor, true, "Simulator: render a textured floor (else a plain one)")                \
  REAL(sim_image_noise, 2.0, 0.0, 50.0, "grey levels",                                          \
       "Simulator: standard deviation of the Gaussian image noise")                              \
  BOOL(sim_odometry_noise, true,                                                                  \
       "Simulator: sample the odometry through the motion model's noise (the alphas)")          \
  REAL(sim_turn_scale, 1.0, 0.5, 1.5, "",                                                        \
       "Simulator: systematic odometry rotation bias: odometry rotation = scale x true "         \
       "rotation (CARMEN's default model: 0.9638)")                                              \
  REAL(sim_drift_rad_per_m, 0.0, -0.5, 0.5, "rad/m",                                             \
       "Simulator: systematic odometry rotation drift per metre travelled")                      \
  INT(sim_landmarks, 200, 0, 100000, "", "Simulator: number of ground-truth wall landmarks")     \
  BOOL(sim_bearings, true, "Simulator: write the visible landmarks' bearings per frame")        \
  REAL(sim_bearing_noise_rad, 0.005, 0.0, 0.5, "rad",                                           \
       "Simulator: standard deviation of the bearing noise")                                     \
  INT(sim_threads, 2, 1, 64, "", "Simulator: rendering threads (the result does not depend on it)") \
  INT(sim_kidnap_frame, -1, -1, 100000, "",                                                       \
      "Simulator: kidnapping: from this frame on the true path is the planned one moved by the "  \
      "rigid motion below while the odometry goes on unchanged (-1 = off)")                      \
  REAL(sim_kidnap_dx_m, 0.0, -100.0, 100.0, "m",                                                 \
       "Simulator kidnapping: x shift, applied after the turn about the world origin")           \
  REAL(sim_kidnap_dy_m, 0.0, -100.0, 100.0, "m",                                                 \
       "Simulator kidnapping: y shift, applied after the turn about the world origin")           \
  REAL(sim_kidnap_dbeta_rad, 1.5707963267948966, -6.2832, 6.2832, "rad",                         \
       "Simulator kidnapping: turn of the path about the world origin (counter-clockwise)")      \
  BOOL(sim_surf_map, false,                                                                       \
       "Simulator: landmarks.txt holds a SURF landmark map (wall points with U-SURF "             \
       "descriptors, from ray casting keypoints of ground-truth views) instead of the texture "   \
       "corners; needs sim_bearings off")                                                        \
  INT(sim_surf_map_every, 5, 1, 100000, "",                                                      \
      "Simulator SURF map: every this many frames, the ground-truth view is rendered again "     \
      "(own noise) and its keypoints are mapped")                                                \
  REAL(sim_surf_map_merge_m, 0.015, 0.0001, 1.0, "m",                                            \
       "Simulator SURF map: wall points of one sign closer than this are one landmark")          \
  INT(sim_surf_map_min_views, 2, 1, 1000, "",                                                    \
      "Simulator SURF map: keep a landmark seen in at least this many mapping views")

namespace monoscope {

// The folder the simulator reads photographs from, by default.
constexpr const char* kDefaultTextureDir = "/usr/share/doc/opencv-doc/examples/data";
// Bumped whenever the generator's output changes for the same options (keys the demo cache).
constexpr int kSimulatorVersion = 2;

struct SimulatorOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_SIMULATOR_PARAMS)
  MotionOptions motion;  // the odometry noise (motion_model and alphas)
  SurfOptions surf;      // the SURF map's extractor (sim_surf_map; upright is forced)
  std::uint64_t seed = 42;
  std::string texture_dir = kDefaultTextureDir;
  bool allow_procedural_textures = true;  // false: an Error when texture_dir has no photographs

  static ParamModule paramModule();
  // The simulator's parameters, the motion and SURF parameters and the seed from p.
  static SimulatorOptions fromParams(const ParamSet& p);
  bool IsValid(std::string* why) const;
  // A canonical text of every option that changes the output (keys the demo cache).
  std::string canonical() const;
};

struct Wall {
  Eigen::Vector2d a, b;  // floor end points, m
  double height_m = 2.5;
  int texture = 0;
  double texel_m = 0.004;    // texture pixel size on the wall
  double offset_m = 0.0;     // texture shift along the wall
};

struct SimWorld {
  std::vector<Wall> walls;
  bool floor_textured = true;
  int floor_texture = 0;
  double floor_texel_m = 0.004;
  std::uint8_t plain_floor_grey = 110;
  std::uint8_t ceiling_grey = 96;
  // Grey textures, each a mip pyramid (level 0 full size, then halved).
  std::vector<std::vector<cv::Mat>> textures;
  std::vector<std::string> texture_names;  // file names, or "procedural-N"
  std::string texture_source;              // "photographs (dir)" or "procedural"
};

// The world for a trajectory; textures from o.texture_dir (or procedural; see the top).
// Throws Error when allow_procedural_textures is false and no photograph is found.
SimWorld makeWorld(const SimulatorOptions& o);
// The planned poses, one per frame: the ground truth unless kidnapped.
std::vector<Pose2> makeTrajectory(const SimulatorOptions& o);
// The true poses for the planned ones (kidnapping, see the top; a copy when it is off).
std::vector<Pose2> kidnapTrajectory(const SimulatorOptions& o, const std::vector<Pose2>& planned);
// The first frame whose robot centre is outside the world's free space (inside the outer walls,
// outside every pillar, at least clearance_m from every wall), or -1.
long firstPoseOutsideFreeSpace(const SimWorld& w, const std::vector<Pose2>& path,
                               double clearance_m);
// The nearest wall point hit by the ray origin + lam * dir (lam > 0), within the wall's height;
// false when the ray meets the floor (z = 0) first or no wall.
bool castRayToWalls(const SimWorld& w, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                    Eigen::Vector3d* hit);

struct SurfMapStats {
  std::size_t views = 0;      // mapping views rendered
  std::size_t keypoints = 0;  // keypoints extracted in them
  std::size_t wall_hits = 0;  // keypoints whose ray met a wall
  std::size_t landmarks = 0;  // kept (seen in >= sim_surf_map_min_views views)
};
// The SURF landmark map of the top, from the true poses `truth` (one per log frame).
LandmarkMap makeSurfLandmarkMap(const SimulatorOptions& o, const SimWorld& w,
                                const std::vector<Pose2>& truth, SurfMapStats* stats = nullptr);
// The odometry poses for the ground truth (bias and noise as at the top).
std::vector<Pose2> makeOdometry(const SimulatorOptions& o, const std::vector<Pose2>& truth);
// The ground-truth landmarks on the walls.
LandmarkMap makeLandmarks(const SimulatorOptions& o, const SimWorld& w);
PinholeCamera simulatorCamera(const SimulatorOptions& o);
CameraMount simulatorMount(const SimulatorOptions& o);

class SimRenderer {
 public:
  SimRenderer(const SimWorld& world, const PinholeCamera& cam, const CameraMount& mount);
  // Renders the 8-bit grey image at robot pose `pose`; noise as at the top (frame = the
  // frame index used to derive the noise stream from `noiseBase`; sigma 0 for none).
  cv::Mat render(const Pose2& pose, double noiseSigma = 0.0, const Rng* noiseBase = nullptr,
                 std::uint64_t frame = 0) const;
  // Distance along the floor-plane ray from (x, y) in direction (dx, dy) (unit) to the first
  // wall, or +inf. Used for landmark occlusion.
  double wallDistance2d(const Eigen::Vector2d& from, const Eigen::Vector2d& dir) const;

 private:
  const SimWorld& world_;
  PinholeCamera cam_;
  CameraMount mount_;
  std::vector<Eigen::Vector3f> rays_;  // unit rays in the camera frame, row-major
  bool cullBehind_ = false;            // every ray points ahead: skip walls behind the camera
  bool columnCoherent_ = false;        // level, undistorted, equal walls: one wall test per column
  void renderRows(const Pose2& pose, int y0, int y1, cv::Mat& img) const;
};

struct SimulatedLog {
  std::string dir;
  std::size_t frames = 0;
  std::size_t landmarks = 0;
  std::size_t bearings = 0;
  std::string texture_source;
  std::vector<std::string> notes;  // what the user should know (e.g. procedural textures)
};

// Progress: called after each frame with (done, total); return false to cancel, which throws
// Error("simulation cancelled"): the native files are not written (the images written so far
// remain in outDir; ensureDemoLog removes its temporary folder). The callback is called from
// the simulator's worker threads, one call at a time: a GUI must post to its own thread.
using ProgressFn = std::function<bool(std::size_t done, std::size_t total)>;

// Generates a log into outDir (created; its log files replaced): images/NNNNNN.png and the
// native files (odometry, ground truth, images, landmarks, bearings, manifest with the camera).
SimulatedLog simulateLog(const SimulatorOptions& o, const std::string& outDir,
                         const ProgressFn& progress = {});

// The options a simulated log was made with, read back from its simulator.txt (logDir is the
// log's folder); nullopt when the folder has none. Throws Error naming the file and line of a
// malformed entry.
std::optional<SimulatorOptions> readSimulatorOptions(const std::string& logDir);
// castRayToWalls, and the floor (z = 0) when the ray meets it first: the scene point a ray sees.
bool castRayToScene(const SimWorld& w, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                    Eigen::Vector3d* hit);

// The demo cache folder: $XDG_CACHE_HOME/monoscope, else $HOME/.cache/monoscope.
std::string demoCacheRoot();
// The app's embedded default log: generated once (options from p, default parameters unless
// changed) into demoCacheRoot()/demo-v<version>-<hash of the options>, then reused. Returns
// the log folder. Safe against concurrent callers (generated in a temporary folder, then
// renamed). `cacheRoot` overrides demoCacheRoot() (tests).
std::string ensureDemoLog(const ParamSet& p = ParamSet(), const ProgressFn& progress = {},
                          const std::string& cacheRoot = "");

}  // namespace monoscope
