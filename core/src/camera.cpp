#include "monoscope/camera.h"

#include <cmath>
#include <filesystem>

#include <Eigen/LU>
#include <opencv2/core/persistence.hpp>

#include "monoscope/atomic_file.h"
#include "monoscope/error.h"
#include "yaml_layout.h"

namespace monoscope {

namespace {
bool finite(double v) { return std::isfinite(v); }
}  // namespace

PinholeCamera PinholeCamera::fromFov(int width, int height, double hfov_rad) {
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * hfov_rad);
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

Eigen::Vector2d PinholeCamera::distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* J) const {
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  if (J) {
    // d radial / d r2
    const double dRad = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
    const double dRdx = dRad * 2.0 * x, dRdy = dRad * 2.0 * y;
    (*J)(0, 0) = radial + x * dRdx + 2.0 * p1 * y + p2 * 6.0 * x;
    (*J)(0, 1) = x * dRdy + 2.0 * p1 * x + p2 * 2.0 * y;
    (*J)(1, 0) = y * dRdx + p1 * 2.0 * x + 2.0 * p2 * y;
    (*J)(1, 1) = radial + y * dRdy + p1 * 6.0 * y + 2.0 * p2 * x;
  }
  return {xd, yd};
}

bool PinholeCamera::undistort(const Eigen::Vector2d& xd, Eigen::Vector2d* xn) const {
  if (!hasDistortion()) {
    *xn = xd;
    return true;
  }
  // Newton's method from the distorted point; each step checked to reduce the residual,
  // halving it otherwise (a damped Newton), so it cannot run away near the fold of the
  // polynomial.
  Eigen::Vector2d x = xd;
  Eigen::Matrix2d J;
  Eigen::Vector2d f = distort(x, &J) - xd;
  double err = f.squaredNorm();
  for (int it = 0; it < 50 && err > 1e-26; ++it) {
    const double det = J.determinant();
    Eigen::Vector2d step;
    if (std::fabs(det) > 1e-12)
      step = J.inverse() * f;
    else
      step = f;  // fixed-point step
    double lambda = 1.0;
    bool improved = false;
    for (int h = 0; h < 30; ++h) {
      const Eigen::Vector2d xt = x - lambda * step;
      Eigen::Matrix2d Jt;
      const Eigen::Vector2d ft = distort(xt, &Jt) - xd;
      if (ft.squaredNorm() < err) {
        x = xt;
        f = ft;
        J = Jt;
        err = ft.squaredNorm();
        improved = true;
        break;
      }
      lambda *= 0.5;
    }
    if (!improved) break;
  }
  *xn = x;
  // Converged when the residual is far below a thousandth of a pixel at any focal length.
  return err < 1e-18;
}

bool PinholeCamera::project(const Eigen::Vector3d& pc, Eigen::Vector2d* uv,
                            Eigen::Matrix<double, 2, 3>* J) const {
  const double Z = pc.z();
  if (!(Z > 1e-9)) return false;
  const double iz = 1.0 / Z;
  const Eigen::Vector2d xn(pc.x() * iz, pc.y() * iz);
  Eigen::Matrix2d Jd;
  const Eigen::Vector2d xd = distort(xn, J ? &Jd : nullptr);
  *uv = Eigen::Vector2d(fx * xd.x() + cx, fy * xd.y() + cy);
  if (J) {
    Eigen::Matrix<double, 2, 3> Jn;  // d xn / d pc
    Jn << iz, 0.0, -pc.x() * iz * iz, 0.0, iz, -pc.y() * iz * iz;
    Eigen::Matrix2d Jk;
    Jk << fx, 0.0, 0.0, fy;
    *J = Jk * Jd * Jn;
  }
  return true;
}

Eigen::Vector3d PinholeCamera::unproject(const Eigen::Vector2d& uv) const {
  const Eigen::Vector2d xd((uv.x() - cx) / fx, (uv.y() - cy) / fy);
  Eigen::Vector2d xn;
  undistort(xd, &xn);
  return Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
}

cv::Mat PinholeCamera::distortionCoefficients() const {
  return (cv::Mat_<double>(1, 5) << k1, k2, p1, p2, k3);
}

bool PinholeCamera::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (width <= 0 || height <= 0)
    return fail("camera image size " + std::to_string(width) + "x" + std::to_string(height) +
                ": must be positive");
  if (!finite(fx) || !finite(fy) || fx <= 0 || fy <= 0)
    return fail("camera focal lengths fx, fy must be positive and finite");
  if (!finite(cx) || !finite(cy)) return fail("camera principal point must be finite");
  if (!finite(k1) || !finite(k2) || !finite(p1) || !finite(p2) || !finite(k3))
    return fail("camera distortion coefficients must be finite");
  return true;
}

bool PinholeCamera::operator==(const PinholeCamera& o) const {
  return width == o.width && height == o.height && fx == o.fx && fy == o.fy && cx == o.cx &&
         cy == o.cy && k1 == o.k1 && k2 == o.k2 && p1 == o.p1 && p2 == o.p2 && k3 == o.k3;
}

// A function-try-block: no cv::Exception (malformed YAML met by FileNode's readers) escapes.
PinholeCamera PinholeCamera::readOpenCvCalibration(const std::string& path) try {
  if (!std::filesystem::is_regular_file(path))
    throw Error(path + ": cannot open camera calibration (no such file)");
  detail::checkYamlTopLevelLayoutOfFile(path);
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ))
      throw Error(path + ": cannot open camera calibration");
  } catch (const cv::Exception& e) {
    throw Error(path + ": not an OpenCV calibration file (" + e.msg + ")");
  }
  PinholeCamera c;
  // OpenCV's accessors throw cv::Exception on malformed nodes (e.g. a matrix with a wrong
  // "dt" or too few "data" values): every such failure is reported as the file's error.
  try {
      auto readInt = [&](const char* key) {
      const cv::FileNode n = fs[key];
      if (n.empty()) throw Error(path + ": missing node '" + key + "'");
      if (!n.isInt() && !n.isReal()) throw Error(path + ": node '" + key + "' is not a number");
      const double v = n.real();
      if (v != std::floor(v) || v <= 0 || v > 1e6)
        throw Error(path + ": node '" + key + "' = " + std::to_string(v) +
                    ": must be a positive integer");
      return static_cast<int>(v);
    };
    auto readMat = [&](const char* key) {
      const cv::FileNode n = fs[key];
      if (n.empty()) throw Error(path + ": missing node '" + key + "'");
      // The header first: OpenCV would allocate rows x cols of a malformed one (a string for
      // "rows" read as a huge size) before it finds too few data values.
      if (!n.isMap()) throw Error(path + ": node '" + key + "' is not a matrix (rows, cols, dt, data)");
      for (const char* dim : {"rows", "cols"}) {
        const cv::FileNode d = n[dim];
        if (!d.isInt() || d.real() < 1 || d.real() > 64)
          throw Error(path + ": node '" + key + "." + dim + "' must be an integer in [1, 64]");
      }
      const cv::FileNode data = n["data"];
      if (!data.isSeq() ||
          data.size() != static_cast<std::size_t>(static_cast<int>(n["rows"]) * static_cast<int>(n["cols"])))
        throw Error(path + ": node '" + key + ".data' must be a list of rows x cols numbers");
      cv::Mat m;
      try {
        n >> m;
      } catch (const cv::Exception& e) {
        throw Error(path + ": node '" + key + "' is not a matrix (" + e.msg + ")");
      }
      if (m.empty()) throw Error(path + ": node '" + key + "' is not a matrix");
      m.convertTo(m, CV_64F);
      return m;
    };
    c.width = readInt("image_width");
    c.height = readInt("image_height");
    const cv::Mat K = readMat("camera_matrix");
    if (K.rows != 3 || K.cols != 3)
      throw Error(path + ": node 'camera_matrix' must be 3x3, is " + std::to_string(K.rows) + "x" +
                  std::to_string(K.cols));
    if (K.at<double>(0, 1) != 0.0 || K.at<double>(1, 0) != 0.0 || K.at<double>(2, 0) != 0.0 ||
        K.at<double>(2, 1) != 0.0 || K.at<double>(2, 2) != 1.0)
      throw Error(path + ": node 'camera_matrix' must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
    c.fx = K.at<double>(0, 0);
    c.fy = K.at<double>(1, 1);
    c.cx = K.at<double>(0, 2);
    c.cy = K.at<double>(1, 2);
    const cv::Mat D = readMat("distortion_coefficients").reshape(1, 1);
    const int n = D.cols;
    if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14)
      throw Error(path + ": node 'distortion_coefficients' has " + std::to_string(n) +
                  " values; OpenCV's layouts have 4, 5, 8, 12 or 14");
    c.k1 = D.at<double>(0, 0);
    c.k2 = D.at<double>(0, 1);
    c.p1 = D.at<double>(0, 2);
    c.p2 = D.at<double>(0, 3);
    c.k3 = n > 4 ? D.at<double>(0, 4) : 0.0;
    for (int i = 5; i < n; ++i)
      if (D.at<double>(0, i) != 0.0)
        throw Error(path + ": node 'distortion_coefficients' value " + std::to_string(i + 1) +
                    " is not 0: only Brown-Conrady k1 k2 p1 p2 k3 is supported (rational and "
                    "thin-prism terms are not)");
  } catch (const cv::Exception& e) {
    throw Error(path + ": not a valid OpenCV calibration file (" + e.msg + ")");
  }
  std::string why;
  if (!c.IsValid(&why)) throw Error(path + ": " + why);
  return c;
} catch (const Error&) {
  throw;
} catch (const cv::Exception& e) {
  throw Error(path + ": not a readable OpenCV calibration (" + e.msg + ")");
} catch (const std::exception& e) {
  // OpenCV's parsers let the standard library's exceptions through (a std::length_error
  // from a malformed YAML key, fuzz_calibration).
  throw Error(path + ": not a readable OpenCV calibration (" + e.what() + ")");
}

void PinholeCamera::writeOpenCvCalibration(const std::string& path) const {
  std::string text;
  try {
    const bool xml = path.size() >= 4 && path.compare(path.size() - 4, 4, ".xml") == 0;
    cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
                                 (xml ? cv::FileStorage::FORMAT_XML : cv::FileStorage::FORMAT_YAML));
    if (!fs.isOpened()) throw Error(path + ": cannot write");
    fs << "image_width" << width << "image_height" << height;
    fs << "camera_matrix" << cv::Mat(cameraMatrix());
    fs << "distortion_coefficients" << distortionCoefficients();
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw Error(path + ": cannot write camera calibration (" + e.msg + ")");
  }
  writeFileAtomic(path, text);
}

// ---------------------------------------------------------------- mount

Eigen::Vector3d CameraMount::centre(const Pose2& r) const {
  return {r.x - forward_m * std::sin(r.beta), r.y + forward_m * std::cos(r.beta), height_m};
}

Eigen::Matrix3d CameraMount::worldToCameraRotation(double beta) const {
  const double h = beta + yaw_rad;
  const double sh = std::sin(h), ch = std::cos(h);
  const double sp = std::sin(pitch_rad), cp = std::cos(pitch_rad);
  const Eigen::Vector3d fwd(-sh, ch, 0.0), right(ch, sh, 0.0), up(0.0, 0.0, 1.0);
  Eigen::Matrix3d R;
  R.row(0) = right.transpose();
  R.row(1) = (sp * fwd - cp * up).transpose();
  R.row(2) = (cp * fwd + sp * up).transpose();
  return R;
}

Eigen::Vector3d CameraMount::toCamera(const Pose2& r, const Eigen::Vector3d& pw,
                                      Eigen::Matrix3d* J_pose, Eigen::Matrix3d* J_point) const {
  const Eigen::Matrix3d R = worldToCameraRotation(r.beta);
  const Eigen::Vector3d d = pw - centre(r);
  const Eigen::Vector3d pc = R * d;
  if (J_point) *J_point = R;
  if (J_pose) {
    // d pc / d(x, y) = -R·e_x, -R·e_y. For beta, R and the centre both move:
    // d pc / d beta = dR/dbeta·d - R·dC/dbeta.
    const double h = r.beta + yaw_rad;
    const double sh = std::sin(h), ch = std::cos(h);
    const double sp = std::sin(pitch_rad), cp = std::cos(pitch_rad);
    const Eigen::Vector3d dFwd(-ch, -sh, 0.0), dRight(-sh, ch, 0.0);
    Eigen::Matrix3d dR;
    dR.row(0) = dRight.transpose();
    dR.row(1) = (sp * dFwd).transpose();
    dR.row(2) = (cp * dFwd).transpose();
    const Eigen::Vector3d dC(-forward_m * std::cos(r.beta), -forward_m * std::sin(r.beta), 0.0);
    J_pose->col(0) = -R.col(0);
    J_pose->col(1) = -R.col(1);
    J_pose->col(2) = dR * d - R * dC;
  }
  return pc;
}

Eigen::Vector3d CameraMount::directionToWorld(const Pose2& r, const Eigen::Vector3d& dc) const {
  return worldToCameraRotation(r.beta).transpose() * dc;
}

bool CameraMount::IsValid(std::string* why) const {
  if (!finite(height_m) || !finite(pitch_rad) || !finite(yaw_rad) || !finite(forward_m)) {
    if (why) *why = "camera mount: height, pitch, yaw and forward offset must be finite";
    return false;
  }
  if (std::fabs(pitch_rad) >= kPi / 2) {
    if (why) *why = "camera mount: |pitch| must be below pi/2";
    return false;
  }
  return true;
}

bool projectWorldPoint(const PinholeCamera& cam, const CameraMount& mount, const Pose2& robot,
                       const Eigen::Vector3d& pw, Eigen::Vector2d* uv,
                       Eigen::Matrix<double, 2, 3>* J_pose, Eigen::Matrix<double, 2, 3>* J_point) {
  const bool wantJ = J_pose || J_point;
  Eigen::Matrix3d Jp, Jw;
  const Eigen::Vector3d pc =
      mount.toCamera(robot, pw, J_pose ? &Jp : nullptr, J_point ? &Jw : nullptr);
  Eigen::Matrix<double, 2, 3> Jc;
  if (!cam.project(pc, uv, wantJ ? &Jc : nullptr)) return false;
  if (J_pose) *J_pose = Jc * Jp;
  if (J_point) *J_point = Jc * Jw;
  return true;
}

double pixelBearing(const PinholeCamera& cam, const CameraMount& mount,
                    const Eigen::Vector2d& uv) {
  const Eigen::Vector3d dc = cam.unproject(uv);
  // Into the world frame of a robot at the origin facing +y (beta = 0).
  const Eigen::Vector3d dw = mount.directionToWorld(Pose2(0, 0, 0), dc);
  return wrapPi(std::atan2(-dw.x(), dw.y()));
}

// ---------------------------------------------------------------- bearing sensor

Eigen::Vector2d BearingSensor::position(const Pose2& r) const {
  return {r.x - forward_m * std::sin(r.beta), r.y + forward_m * std::cos(r.beta)};
}

double BearingSensor::bearing(const Pose2& r, const Eigen::Vector2d& pw, Eigen::RowVector3d* J_pose,
                              Eigen::RowVector2d* J_point) const {
  const Eigen::Vector2d s = position(r);
  const double dx = pw.x() - s.x(), dy = pw.y() - s.y();
  const double q = dx * dx + dy * dy;
  if (q == 0.0) {
    if (J_pose) J_pose->setZero();
    if (J_point) J_point->setZero();
    return 0.0;
  }
  // Direction of (dx, dy) in the beta convention is atan2(-dx, dy).
  const double b = wrapPi(std::atan2(-dx, dy) - r.beta - yaw_rad);
  // d atan2(-dx, dy) / d dx = -dy / q, / d dy = dx / q.
  const double gx = -dy / q, gy = dx / q;
  if (J_point) *J_point << gx, gy;
  if (J_pose) {
    // s depends on beta: ds/dbeta = forward_m·(-cos beta, -sin beta); d(dx, dy)/dbeta = -ds.
    const double dsx = -forward_m * std::cos(r.beta), dsy = -forward_m * std::sin(r.beta);
    *J_pose << -gx, -gy, -(gx * dsx + gy * dsy) - 1.0;
  }
  return b;
}

bool BearingSensor::IsValid(std::string* why) const {
  if (!finite(fov_half_rad) || fov_half_rad <= 0 || fov_half_rad > kPi) {
    if (why) *why = "bearing sensor: fov_half_rad must be in (0, pi]";
    return false;
  }
  if (!finite(forward_m) || !finite(yaw_rad)) {
    if (why) *why = "bearing sensor: offsets must be finite";
    return false;
  }
  return true;
}

}  // namespace monoscope
