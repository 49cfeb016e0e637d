// Monoscope: the camera. A pinhole with Brown-Conrady distortion (OpenCV's model and order
// k1, k2, p1, p2, k3), the robot-to-camera mount, and the 1-D bearing sensor of bearing-only
// logs (MRCLAM).
//
//   PinholeCamera cam = PinholeCamera::fromFov(640, 480, 1.0);   // width, height, hfov (rad)
//   CameraMount mount;  mount.height_m = 0.5;                    // on the robot, level
//   Eigen::Vector2d uv;
//   if (projectWorldPoint(cam, mount, robotPose, pointWorld, &uv)) ...;   // pixel of a point
//   Eigen::Vector3d ray = cam.unproject(uv);                      // unit ray, camera frame
//
// Frames: world x, y on the floor as in Pose2 (geometry.h), z up, metres; the camera frame is
// OpenCV's (x right, y down, z along the optical axis); pixel (0, 0) is the centre of the
// top-left pixel. Jacobians are optional output pointers (nullptr skips the work).
// docs/camera.md gives the frames, the mount and the distortion equations.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "monoscope/geometry.h"

namespace monoscope {

struct PinholeCamera {
  int width = 640;   // px
  int height = 480;  // px
  double fx = 500.0, fy = 500.0;  // px
  double cx = 319.5, cy = 239.5;  // px
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;  // OpenCV's order

  // A camera with no distortion, the principal point at the image centre and the given
  // horizontal field of view (full angle, rad).
  static PinholeCamera fromFov(int width, int height, double hfov_rad);

  bool hasDistortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }

  // Normalised (x, y) -> distorted normalised (x_d, y_d); J = d(x_d, y_d) / d(x, y).
  Eigen::Vector2d distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* J = nullptr) const;
  // Distorted normalised -> normalised, iteratively. Returns false when it did not converge
  // (far outside the region where the distortion polynomial is invertible); *xn is the best
  // estimate then.
  bool undistort(const Eigen::Vector2d& xd, Eigen::Vector2d* xn) const;

  // Projects a point given in the camera frame. Returns false (and leaves *uv unchanged) when
  // Z <= 1e-9 (at or behind the camera). J = d(u, v) / d(X, Y, Z). The pixel may lie outside
  // the image: use inImage().
  bool project(const Eigen::Vector3d& pc, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const;
  // The unit ray (camera frame, z > 0) through pixel (u, v), after undistortion.
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv) const;

  bool inImage(const Eigen::Vector2d& uv, double margin_px = 0.0) const {
    return uv.x() >= -0.5 + margin_px && uv.y() >= -0.5 + margin_px &&
           uv.x() <= width - 0.5 - margin_px && uv.y() <= height - 0.5 - margin_px;
  }

  cv::Matx33d cameraMatrix() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }
  cv::Mat distortionCoefficients() const;  // 1x5 CV_64F, (k1, k2, p1, p2, k3)

  // Positive focal lengths and image size, finite coefficients; else false with why.
  bool IsValid(std::string* why) const;

  // OpenCV calibration YAML/XML (cv::FileStorage): `camera_matrix` (3x3), and
  // `distortion_coefficients` (4, 5, 8, 12 or 14 values; only k1 k2 p1 p2 k3 are used, the
  // others must be 0), `image_width`, `image_height`. Throws Error naming the file and the
  // missing or malformed node.
  static PinholeCamera readOpenCvCalibration(const std::string& path);
  void writeOpenCvCalibration(const std::string& path) const;

  bool operator==(const PinholeCamera& o) const;
};

// CALIBRATION FILES (calibration.cpp), recognised by content:
// * "opencv": OpenCV FileStorage YAML/XML, camera_matrix as an opencv-matrix
//   (PinholeCamera::readOpenCvCalibration); a 'fisheye_model' flag set is refused.
// * "ros": ROS camera_calibration YAML: image_width, image_height, camera_matrix and
//   distortion_coefficients as {rows, cols, data: [...]}, distortion_model.
// * "euroc": EuRoC MAV sensor.yaml: camera_model (pinhole), resolution [w, h], intrinsics
//   [fu, fv, cu, cv], distortion_model, distortion_coefficients [k1, k2, p1, p2].
// * "kitti": KITTI calib.txt (the P0 line; it has no image size: pass width and height) or a
//   raw drive's calib_cam_to_cam.txt (P_rect_00 and S_rect_00).
// Distortion models: plumb_bob / radial-tangential (and rational_polynomial whose extra terms
// are 0) are read as Brown-Conrady; equidistant / fisheye and every other model are refused by
// an Error naming the model, never read as plumb-bob. Every failure is an Error naming the file
// (and the line or node); no cv::Exception escapes.
std::string calibrationFormat(const std::string& path);  // "opencv", "ros", "euroc", "kitti", ""
PinholeCamera readCameraCalibration(const std::string& path, int width = 0, int height = 0);

struct CameraMount {
  double height_m = 0.30;  // camera centre above the floor
  double pitch_rad = 0.0;  // tilt of the optical axis, > 0 looks up
  double yaw_rad = 0.0;    // optical axis turned counter-clockwise from the robot's forward axis
  double forward_m = 0.0;  // camera centre ahead of the robot's centre

  // Camera centre in the world.
  Eigen::Vector3d centre(const Pose2& robot) const;
  // Rotation whose rows are the camera axes (x right, y down, z optical) in world coordinates:
  // p_camera = R·(p_world - centre).
  Eigen::Matrix3d worldToCameraRotation(double beta) const;

  // World point -> camera frame. J_pose = d(p_camera) / d(x, y, beta) of the robot,
  // J_point = d(p_camera) / d(p_world) (= R).
  Eigen::Vector3d toCamera(const Pose2& robot, const Eigen::Vector3d& pw,
                           Eigen::Matrix3d* J_pose = nullptr,
                           Eigen::Matrix3d* J_point = nullptr) const;
  // Camera-frame direction -> world direction.
  Eigen::Vector3d directionToWorld(const Pose2& robot, const Eigen::Vector3d& dc) const;

  bool IsValid(std::string* why) const;
  bool operator==(const CameraMount& o) const {
    return height_m == o.height_m && pitch_rad == o.pitch_rad && yaw_rad == o.yaw_rad &&
           forward_m == o.forward_m;
  }
};

// Projects a world point seen from a robot pose through the mount. Returns false when the point
// is behind the camera. J_pose = d(u, v) / d(x, y, beta); J_point = d(u, v) / d(p_world).
bool projectWorldPoint(const PinholeCamera& cam, const CameraMount& mount, const Pose2& robot,
                       const Eigen::Vector3d& pw, Eigen::Vector2d* uv,
                       Eigen::Matrix<double, 2, 3>* J_pose = nullptr,
                       Eigen::Matrix<double, 2, 3>* J_point = nullptr);

// The horizontal bearing of pixel (u, v) relative to the robot's forward axis, counter-clockwise
// positive, (-pi, pi]: the ray is turned into the robot frame and its floor-plane direction is
// taken. This is how a camera feature becomes a bearing-only observation.
double pixelBearing(const PinholeCamera& cam, const CameraMount& mount,
                    const Eigen::Vector2d& uv);

// A 1-D bearing sensor (MRCLAM's barcode camera). The bearing of a point is the angle from the
// sensor's axis (the robot's forward axis turned by yaw_rad) to the point, counter-clockwise
// positive, wrapped to (-pi, pi]; MRCLAM's bearings follow the same sign (positive = left).
struct BearingSensor {
  double fov_half_rad = 0.6;  // a point is visible when |bearing| <= fov_half_rad
  double forward_m = 0.0;     // sensor ahead of the robot's centre
  double yaw_rad = 0.0;       // sensor axis turned counter-clockwise from the robot's forward

  // Bearing of world point (px, py). J_pose = d bearing / d(x, y, beta),
  // J_point = d bearing / d(px, py). At the sensor position itself the bearing is 0 and the
  // Jacobians are zero.
  double bearing(const Pose2& robot, const Eigen::Vector2d& pw,
                 Eigen::RowVector3d* J_pose = nullptr,
                 Eigen::RowVector2d* J_point = nullptr) const;
  bool inView(double bearing_rad) const { return std::fabs(bearing_rad) <= fov_half_rad; }
  // Sensor position in the world.
  Eigen::Vector2d position(const Pose2& robot) const;

  bool IsValid(std::string* why) const;
};

}  // namespace monoscope
