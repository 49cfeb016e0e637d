// Monoscope: logs. One Dataset interface with random access to frame k (the GUI seeks), and
// the readers behind it: native (docs/log-format.md), UTIAS MRCLAM, TUM RGB-D, CARMEN, KITTI
// odometry sequences.
//
// SYNTHETIC ODOMETRY: a log without wheel odometry (KITTI's odometry benchmark) is refused
// unless data_odometry_from_truth is set; then its odometry is made from the ground truth's
// steps the way the simulator makes it (makeOdometry in simulator.h: the FSR steps with the
// sim_turn_scale / sim_drift_rad_per_m bias, sampled through the motion model's alphas from
// `seed`), and DatasetInfo::odometry_synthetic, the name and the warnings say so.
//
//   std::unique_ptr<Dataset> d = openDataset("path/to/log");   // or "MRCLAM_Dataset6#robot2"
//   for (std::size_t k = 0; k < d->size(); ++k) {
//     const Frame& f = d->frame(k);       // time, odometry pose, bearings, ground truth
//     cv::Mat img = d->image(k);          // loaded lazily (camera logs)
//   }
//
// A frame is one step of the filter. Poses are Pose2 (geometry.h); every reader converts its
// source's heading convention at the edge; times are seconds of the source's clock. Every
// reader throws Error "file:line: what" on bad input (docs/log-format.md, "Bad input"). A loaded
// Dataset is immutable apart from its image cache: frame() and image() may be called from any
// thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "monoscope/camera.h"
#include "monoscope/geometry.h"
#include "monoscope/motion.h"
#include "monoscope/params.h"

// The dataset readers' parameters (see params.h).
#define MONOSCOPE_DATASET_PARAMS(REAL, INT, BOOL, CHOICE)                                      \
  INT(data_robot, 1, 1, 5, "",                                                                 \
      "MRCLAM: the robot whose log is read (1..5); a path ending in '#robotN' overrides it")   \
  CHOICE(data_frames, "measurements", "measurements|rate",                                      \
         "MRCLAM and CARMEN: how frames are made. measurements = one frame per burst of "       \
         "observations (and odometry-only frames to fill gaps longer than 1/data_frame_rate), " \
         "rate = frames at a fixed rate, observations go to the nearest frame")                 \
  REAL(data_frame_rate_hz, 5.0, 0.1, 200.0, "Hz",                                               \
       "MRCLAM and CARMEN: frame rate of the rate mode; the minimum rate of the measurements "  \
       "mode")                                                                                  \
  REAL(data_group_s, 0.05, 0.0, 1.0, "s",                                                      \
       "MRCLAM: observations whose times differ by at most this make one burst (one frame)")    \
  REAL(data_max_time_diff_s, 0.02, 0.0, 1.0, "s",                                              \
       "Native and TUM: largest time difference when images or ground truth are associated "    \
       "with frames")                                                                           \
  BOOL(data_strict, false,                                                                      \
       "Refuse a file whose last line is truncated instead of loading what is valid and "       \
       "listing what was dropped in the dataset's warnings")                                    \
  BOOL(data_odometry_from_truth, false,                                                         \
       "Logs without odometry (KITTI odometry sequences): make a synthetic odometry from the "  \
       "ground truth's steps through the motion model (the alphas, sim_turn_scale, "            \
       "sim_drift_rad_per_m, seed); off, such a log is refused")                                \
  REAL(data_camera_height_m, 1.65, 0.01, 20.0, "m",                                            \
       "KITTI and ROS bags: the camera's height above the floor (KITTI's car: about 1.65 m)")  \
  REAL(data_camera_pitch_rad, 0.0, -0.6, 0.6, "rad",                                           \
       "KITTI and ROS bags: the camera's pitch (> 0 looks up; KITTI's camera looks forward, "  \
       "level)")                                                                                \
  INT(data_bag_image_topic, 0, 0, 100000, "",                                                  \
      "ROS bags: the image topic, numbered as `monoscope-cli dataset BAG` lists the "           \
      "sensor_msgs/Image and CompressedImage topics (1 = the first); 0 = the only one")         \
  INT(data_bag_odometry_topic, 0, -1, 100000, "",                                              \
      "ROS bags: the nav_msgs/Odometry topic, numbered as listed (1 = the first); 0 = the "     \
      "only one (none: no odometry); -1 = ignore the bag's odometry")                           \
  INT(data_bag_camera_info_topic, 0, -1, 100000, "",                                           \
      "ROS bags: the sensor_msgs/CameraInfo topic, numbered as listed; 0 = the only one, or "   \
      "the one beside the image topic; -1 = none (no camera)")                                  \
  INT(data_bag_truth_frames, 0, -1, 100000, "",                                               \
      "ROS bags: the tf parent->child pair that is the ground truth, numbered as listed; "      \
      "0 = the only pair of the bag's tf messages (none when there are several); -1 = no "      \
      "ground truth")

namespace monoscope {

struct DatasetOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_DATASET_PARAMS)
  // data_odometry_from_truth's model (not data_* parameters: fromParams copies the motion
  // parameters, sim_turn_scale, sim_drift_rad_per_m and seed).
  MotionOptions motion;
  double odometry_turn_scale = 1.0;       // odometry rotation = scale x true rotation
  double odometry_drift_rad_per_m = 0.0;  // + drift x |forward step|
  std::uint64_t seed = 42;

  static ParamModule paramModule();
  static DatasetOptions fromParams(const ParamSet& p);
  bool IsValid(std::string* why) const;
};

struct TimedPose {
  double t = 0.0;  // s
  Pose2 pose;
};

// One bearing-only observation.
struct BearingObservation {
  double t = 0.0;            // s, its own timestamp (may differ from the frame's time)
  double bearing_rad = 0.0;  // from the sensor's axis, counter-clockwise positive, (-pi, pi]
  int landmark_id = -1;      // id in the dataset's LandmarkMap; -1 when it is not a landmark
                             // (MRCLAM: another robot's barcode, see `subject`)
  int barcode = -1;          // the source's raw code (MRCLAM barcode), -1 if none
  int subject = -1;          // MRCLAM subject number (1-5 robots, 6-20 landmarks), -1 if none
  // The source's range, KEPT ASIDE FOR REFERENCE ONLY (plots, checks): a bearing-only
  // estimator must not use it. NaN when the source has none.
  double range_ref_m = std::numeric_limits<double>::quiet_NaN();
};

struct Frame {
  std::size_t index = 0;
  double t = 0.0;               // s
  Pose2 odometry;               // the odometry (dead-reckoning) pose at t
  std::string image_path;       // absolute or relative to the working directory; empty if none
  std::vector<BearingObservation> bearings;  // sorted by time; empty if none
  std::optional<Pose2> ground_truth;         // at t (interpolated where the source is)
  // The source's full 6-DoF ground truth of the CAMERA, camera-to-world [R | t] (KITTI: in the
  // camera frame of frame 0, x right, y down, z forward), when it has one: the exact geometry
  // between two images (epipolar truth), which the planar ground_truth drops.
  std::optional<Eigen::Matrix<double, 3, 4>> camera_pose_3d;

  bool hasImage() const { return !image_path.empty(); }
};

// A landmark of the map: an id and a 3-D position (world frame, z up). Bearing-only 2-D maps
// (MRCLAM) have no height: has_height = false and position.z() = 0.
struct Landmark {
  int id = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m
  bool has_height = true;
  Eigen::Vector3d position_sd = Eigen::Vector3d::Zero();  // m, 0 when unknown
  int barcode = -1;                                       // MRCLAM barcode, -1 if none
  std::vector<float> descriptor;                          // optional, e.g. a 64-D SURF vector
  int sign = 0;  // the descriptor's Laplacian sign (SURF: +1 / -1), 0 = unknown
};

// The landmark map; landmarks sorted by id, ids unique.
// File format (landmarks.txt, docs/log-format.md): '#' comments, then one landmark per line,
//   id x y z [d1 d2 ... dN]
// (metres; N descriptor values, the same N on every line that has one). Header comments
// "# descriptor: TYPE" name the descriptor type; "# no-height" marks a 2-D map; "# signs"
// means every line has the Laplacian sign (-1, 0 or 1) after z: id x y z sign [d1 ... dN].
// write() adds the signs when any landmark has one.
struct LandmarkMap {
  std::string descriptor_type;  // "" when none, else e.g. "surf64", "sift128", "orb32"
  std::vector<Landmark> landmarks;

  const Landmark* find(int id) const;  // nullptr when absent
  bool empty() const { return landmarks.empty(); }
  std::size_t size() const { return landmarks.size(); }

  static LandmarkMap read(const std::string& path);  // throws Error file:line
  void write(const std::string& path) const;
};

// What a dataset carries (for the GUI's enabling of views and the CLI's checks).
struct DatasetInfo {
  std::string name;         // e.g. "MRCLAM_Dataset6 robot 3", "demo-loop"
  std::string format;       // "native", "mrclam", "tum", "carmen", "memory"
  std::string source;       // the path it was read from
  std::string units = "m rad s";
  bool has_images = false;
  bool has_bearings = false;
  bool has_ground_truth = false;
  // The odometry was made from the ground truth (data_odometry_from_truth); odometry_source
  // says how ("wheel" for a log's own odometry).
  bool odometry_synthetic = false;
  std::string odometry_source = "wheel";
  // What the source holds besides the frames, one line each, for `monoscope-cli dataset`
  // (a ROS bag: its topics with type and message count, and which ones were read).
  std::vector<std::string> contents;
};

class Dataset {
 public:
  virtual ~Dataset() = default;

  virtual const DatasetInfo& info() const = 0;
  virtual std::size_t size() const = 0;
  // Frame k, 0 <= k < size(); throws Error for k out of range.
  virtual const Frame& frame(std::size_t k) const = 0;
  // The image of frame k, 8-bit, as stored (grey or BGR); loaded on demand and cached (a few
  // frames). An empty Mat when the frame has no image. Throws Error "path: cannot read image".
  virtual cv::Mat image(std::size_t k) const = 0;

  // The camera (images) and its mount; the bearing sensor (bearing-only logs).
  virtual const std::optional<PinholeCamera>& camera() const = 0;
  virtual const CameraMount& mount() const = 0;
  virtual const std::optional<BearingSensor>& bearingSensor() const = 0;
  // The landmark map, when the log has one (MRCLAM's 15 landmarks, the simulator's points).
  virtual const std::optional<LandmarkMap>& landmarks() const = 0;
  // Ground truth at the source's own rate (MRCLAM: 100 Hz Vicon), for evaluation; empty if none.
  virtual const std::vector<TimedPose>& groundTruthTrack() const = 0;
  // What the reader dropped or doubted, one line each ("file:line: ..."), in file order.
  virtual const std::vector<std::string>& warnings() const = 0;

  // Convenience.
  bool empty() const { return size() == 0; }
  const std::string& name() const { return info().name; }
  // The frame whose time is nearest to t (0 for an empty dataset... which throws).
  std::size_t frameNearest(double t) const;
  std::vector<TimedPose> odometryTrack() const;      // one pose per frame
  std::vector<TimedPose> groundTruthAtFrames() const;  // frames that have one
};

// The in-memory dataset every reader returns, and the one the simulator builds. Fill the
// public members, then call finalize() (indexes frames, sorts the map, checks times, sets
// info's has_* flags); throws Error when frames are out of order.
class MemoryDataset final : public Dataset {
 public:
  DatasetInfo info_;
  std::vector<Frame> frames;
  std::optional<PinholeCamera> camera_;
  CameraMount mount_;
  std::optional<BearingSensor> bearing_sensor;
  std::optional<LandmarkMap> landmark_map;
  std::vector<TimedPose> ground_truth_track;
  std::vector<std::string> warning_list;

  void finalize();

  const DatasetInfo& info() const override { return info_; }
  std::size_t size() const override { return frames.size(); }
  const Frame& frame(std::size_t k) const override;
  cv::Mat image(std::size_t k) const override;
  const std::optional<PinholeCamera>& camera() const override { return camera_; }
  const CameraMount& mount() const override { return mount_; }
  const std::optional<BearingSensor>& bearingSensor() const override { return bearing_sensor; }
  const std::optional<LandmarkMap>& landmarks() const override { return landmark_map; }
  const std::vector<TimedPose>& groundTruthTrack() const override { return ground_truth_track; }
  const std::vector<std::string>& warnings() const override { return warning_list; }

 private:
  struct CacheEntry {
    std::size_t k;
    cv::Mat img;
  };
  mutable std::mutex cacheMutex_;
  mutable std::vector<CacheEntry> cache_;  // most recent last
};

// ---- readers ----

// The native folder format (docs/log-format.md).
std::unique_ptr<Dataset> readNativeLog(const std::string& dir, const DatasetOptions& o = {});
// Writes `d` as a native log into `dir` (created if needed; existing log files are replaced).
// Image paths under `dir` are written relative to it, others as absolute paths; images are not
// copied. Throws Error when a file cannot be written.
void writeNativeLog(const Dataset& d, const std::string& dir);

// UTIAS MRCLAM (one robot of a dataset folder). See docs/log-format.md, "MRCLAM":
// * Odometry: the commanded (v, omega) of RobotN_Odometry.dat, each held until the next
//   sample, integrated exactly along circular arcs, starting at the ground-truth pose at the
//   first odometry time (the origin when there is no ground truth).
// * Frames: see data_frames; each frame's time lies within the odometry's time span.
// * Observations: barcodes -> subjects (Barcodes.dat); landmark subjects become landmark ids
//   (landmark_id = subject, 6..20); other robots' barcodes keep landmark_id = -1 (subject set);
//   unknown barcodes are dropped with a warning. Range is kept in range_ref_m only.
// * Ground truth: theta -> beta = theta - pi/2, interpolated at frame times (none where the
//   Vicon track has a gap longer than 0.5 s).
// * Landmarks: Landmark_Groundtruth.dat, has_height = false.
// * Bearing sensor: field of view +-0.6 rad, at the robot's centre.
std::unique_ptr<Dataset> readMrclam(const std::string& dir, int robot, const DatasetOptions& o = {});

// TUM RGB-D folder: rgb.txt (t path) gives the frames; groundtruth.txt (t tx ty tz qx qy qz qw)
// is associated within data_max_time_diff_s. TUM has no wheel odometry: the frames' odometry
// poses are the ground truth's floor projection (x, y, yaw about z), flagged in the warnings.
std::unique_ptr<Dataset> readTumRgbd(const std::string& dir, const DatasetOptions& o = {});

// CARMEN log: ODOM lines (ODOM x y theta tv rv accel timestamp hostname logger_timestamp) and,
// where present, TRUEPOS lines (TRUEPOS x y theta x_odom y_odom theta_odom timestamp ...) as
// ground truth. Other message types are skipped (counted in the warnings).
std::unique_ptr<Dataset> readCarmenLog(const std::string& path, const DatasetOptions& o = {});

// KITTI odometry sequence folder `.../sequences/NN` (docs/log-format.md, "KITTI"):
// * Frames: times.txt (one time per line, s), frame k's image image_0/%06d.png (the left grey
//   camera; every listed frame must have its image).
// * Camera: calib.txt's P0 line (3x4, row-major: fx = P[0], cx = P[2], fy = P[5], cy = P[6];
//   rectified, no distortion); the image size from the first image. Other lines (P1..P3, Tr)
//   are read as numbers and otherwise ignored.
// * Ground truth: ../../poses/NN.txt where present, one 3x4 [R|t] per frame (the camera at
//   frame k in the camera frame of frame 0: x right, y down, z forward). The planar pose is
//   x = t_x, y = t_z and beta = atan2(-R_02, R_22): the heading of the optical axis (R's third
//   column) projected on the frame-0 camera's x-z plane (the road), beta = 0 along +y (the
//   first frame's view), counter-clockwise seen from above (world z = -camera y). Height,
//   pitch and roll changes of the car are dropped.
// * Mount: data_camera_height_m above the road, data_camera_pitch_rad, no yaw or offset (the
//   planar pose is the camera's own).
// * Odometry: none; data_odometry_from_truth makes it (see the top), else Error.
std::unique_ptr<Dataset> readKittiOdometry(const std::string& dir, const DatasetOptions& o = {});

// ROS 1 bag (a file starting "#ROSBAG V2.0"; docs/log-format.md, "ROS 1 bags"), read with
// Debian's librosbag-storage:
// * Frames: one per message of the image topic (sensor_msgs/Image: mono8, mono16, rgb8, bgr8,
//   rgba8, bgra8, 8UC1, 8UC3; or sensor_msgs/CompressedImage: what cv::imdecode reads), at
//   its header stamp (s, the bag's clock). Images are read from the bag when shown.
// * Camera: the first sensor_msgs/CameraInfo (K; D as plumb_bob or rational_polynomial with
//   zero rational terms; equidistant refused by name). Mount: data_camera_height_m, _pitch_rad.
// * Odometry: nav_msgs/Odometry's position (x, y) and yaw, beta = yaw - pi/2, interpolated at
//   the image stamps. Ground truth: the tf pair data_bag_truth_frames, likewise.
// * Topics: data_bag_*_topic (0 = automatic); several candidates are an Error listing them.
std::unique_ptr<Dataset> readRosbag(const std::string& path, const DatasetOptions& o = {});

// Opens a path and picks the reader: a folder with manifest.txt -> native; with
// RobotN_Odometry.dat -> MRCLAM (robot from a '#robotN' suffix of the path, else
// o.data_robot); with rgb.txt -> TUM; with calib.txt and times.txt -> KITTI odometry; a file
// starting "#ROSBAG V2.0" -> ROS 1 bag; another file -> CARMEN. Throws Error naming the path
// when nothing fits.
std::unique_ptr<Dataset> openDataset(const std::string& path, const DatasetOptions& o = {});
// The format openDataset would pick ("native", "mrclam", "tum", "kitti", "carmen"), or "" if
// none. A file starting with "#ROSBAG V2.0" is "rosbag" (never read as CARMEN).
std::string detectDatasetFormat(const std::string& path);
// "PATH#robotN" -> (PATH, N), the suffix openDataset reads; (spec, 0) when there is none.
std::pair<std::string, int> splitRobotSuffix(const std::string& spec);

}  // namespace monoscope
