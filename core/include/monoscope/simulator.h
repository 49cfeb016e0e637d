// Monoscope: the simulator. Synthetic logs with ground truth, in the native format.
//
// THE WORLD is a set of vertical textured planar walls standing on the floor (and, optionally,
// the textured floor itself), seen by the dataset's pinhole camera through its mount:
// * loop: a 10 m x 7 m room with a 1.4 m square pillar in the middle; the robot drives an
//   ellipse (3.3 m x 2.2 m semi-axes) around the pillar, counter-clockwise.
// * figure8: the same room with two 0.6 m pillars at (+-2.1, 0); the robot drives a
//   lemniscate (x = 3.6 sin s, y = 2.4 sin s cos s) around them.
// * corridor: a 24 m x 2.6 m corridor; the robot drives down one side, turns around at the end
//   (a 0.5 m radius half circle) and comes back along the other side.
// Textures are real photographs (Debian's opencv-doc examples, read at run time from
// texture_dir, converted to grey): each wall shows one photograph, 3 m wide, tiled. When
// texture_dir has none of them, a procedural texture (seeded blobs, bars and noise: rich in
// corners) is used instead and SimulatedLog::texture_source says "procedural".
//
// RENDERING: ray casting at the camera pose. (With a level camera, no distortion and walls of
// one height, which is the default, the nearest wall is found once per image column, since
// every ray of a column has the same horizontal direction.) Every pixel's ray (after the camera's distortion,
// so images are as distorted as the camera says) is precomputed once in the camera frame; per
// frame it is rotated into the world, intersected with every wall and the floor, and the
// nearest surface is sampled bilinearly from the mip level that matches the pixel's footprint.
// Above the walls is a plain ceiling (grey 96). Optional image noise (sim_image_noise, grey
// levels): approximately Gaussian (the centred sum of four 16-bit uniforms of one draw, scaled
// to that standard deviation), drawn from Rng::split(frame).split(row), so the image does not
// depend on the number of threads. Frames render in parallel (sim_threads).
//
// GROUND TRUTH AND ODOMETRY: the ground-truth poses are equally spaced along the path (speed /
// frame rate apart), facing along it. The odometry step from frame k-1 to k is the true step
// in FSR terms (motion.h: forward, side, rot) with a systematic rotation bias,
//     rot_odom = sim_turn_scale * rot + sim_drift_rad_per_m * |forward|,
// then sampled through the motion model (motion_model and its alphas) when sim_odometry_noise
// is on. sim_turn_scale = 0.9638 reproduces CARMEN's default odometry turn scale. The odometry
// starts at the first ground-truth pose.
//
// LANDMARKS: the ground-truth landmark set is sim_landmarks points on the walls at the
// strongest texture corners (Shi-Tomasi on the texture), spread over the walls round-robin,
// ids 0..n-1 (landmarks.txt). When sim_bearings is on, every frame also lists the bearings of
// the landmarks in the image and not hidden by a wall, with sim_bearing_noise_rad noise
// (bearings.txt; the range is kept aside for reference).
//
// KIDNAPPING (sim_kidnap_frame >= 0): makeTrajectory gives the PLANNED path; the true path
// (ground truth, images, bearings) is the planned one up to frame sim_kidnap_frame - 1 and,
// from that frame on, the planned pose moved by one rigid motion of the plane: turned by
// sim_kidnap_dbeta_rad counter-clockwise about the world origin (the room's centre), then
// shifted by (sim_kidnap_dx_m, sim_kidnap_dy_m); the heading turns by the same angle. The
// odometry is made from the planned path, so it goes on as if nothing happened (no jump), and
// after the kidnap its steps are the true steps again. simulateLog refuses (Error naming the
// kidnap parameters and the frame) a kidnapped path that leaves the free space (outside the
// room, inside a pillar, or closer than 0.15 m to a wall).
//
// SURF LANDMARK MAP (sim_surf_map): SURF keypoints do not sit on the texture corners, so the
// map that a camera log is localized in is built from SURF itself: every sim_surf_map_every
// frames k, the true view half way between frames k and k + 1 is rendered with its own noise
// stream (so no log image is a map image and no map view is a log frame's pose), U-SURF (surf_* parameters, upright forced: the simulated camera never rolls, so the
// orientation only costs time and distinctiveness) is extracted, and each keypoint's ray
// (undistorted, through the mount) is cast from the true camera pose to the nearest wall
// (keypoints whose ray meets the floor or the ceiling first are dropped). Hits of the same
// Laplacian sign within sim_surf_map_merge_m of a landmark merge into it (its position and
// descriptor are the means of its hits; the descriptor renormalised); landmarks seen in fewer
// than sim_surf_map_min_views views are dropped (a keypoint on a silhouette lands on different
// wall points from different views). Ids 0..n-1 in order of first sight. landmarks.txt then
// holds this map (descriptor type "usurf64" or "usurf128", with signs; docs/log-format.md).
//
// DETERMINISM: the same options and seed give the same files, bit for bit.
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
