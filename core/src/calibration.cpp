// Camera calibration files by content: OpenCV FileStorage, ROS camera_calibration YAML, EuRoC
// sensor.yaml, KITTI calib.txt / calib_cam_to_cam.txt. See camera.h, "CALIBRATION FILES".
//
// ROS and EuRoC files are plain YAML 1.1 without OpenCV's "%YAML:1.0" directive; OpenCV 4.6's
// FileStorage reads them once that directive is supplied (in memory), so no YAML library is
// needed. Every cv::Exception is caught here and rethrown as Error naming the file.
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/core/persistence.hpp>

#include "dataset/kitti_calib.h"
#include "monoscope/camera.h"
#include "monoscope/error.h"
#include "yaml_layout.h"

namespace monoscope {

namespace {

std::string readText(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw Error(path + ": cannot open camera calibration (no such file)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open camera calibration");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool startsWithKey(const std::string& text, const char* key) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) return true;
  return false;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The distortion models read as Brown-Conrady (OpenCV's k1 k2 p1 p2 k3). Anything else, the
// fisheye / equidistant models first, is refused by name.
void checkDistortionModel(const std::string& path, const std::string& model) {
  const std::string m = lower(model);
  if (m.empty() || m == "plumb_bob" || m == "radtan" || m == "radial-tangential" ||
      m == "rational_polynomial" || m == "brown" || m == "brown-conrady" || m == "none")
    return;
  if (m == "equidistant" || m == "fisheye" || m == "kannala_brandt" || m == "kb4")
    throw Error(path + ": distortion model '" + model +
                "' (equidistant fisheye) is not supported: Monoscope's camera is a pinhole with "
                "Brown-Conrady (plumb_bob) distortion; rectify the images first");
  throw Error(path + ": distortion model '" + model +
              "' is not supported (plumb_bob / radial-tangential only)");
}

struct Yaml {
  std::string path;
  cv::FileStorage fs;

  cv::FileNode node(const char* key) const { return fs[key]; }
  double number(const cv::FileNode& n, const std::string& what) const {
    if (!n.isInt() && !n.isReal()) throw Error(path + ": '" + what + "' is not a number");
    const double v = n.real();
    if (!std::isfinite(v)) throw Error(path + ": '" + what + "' is not finite");
    return v;
  }
  int size(const char* key) const {
    const cv::FileNode n = node(key);
    if (n.empty()) throw Error(path + ": missing '" + key + "'");
    const double v = number(n, key);
    if (v != std::floor(v) || v <= 0 || v > 1e6)
      throw Error(path + ": '" + key + "' must be a positive integer");
    return static_cast<int>(v);
  }
  std::string text(const char* key) const {
    const cv::FileNode n = node(key);
    if (n.empty()) return "";
    if (!n.isString()) throw Error(path + ": '" + key + "' is not a text");
    return n.string();
  }
  // A sequence of numbers (EuRoC: [a, b, ...]) or a ROS matrix {rows, cols, data: [...]}.
  std::vector<double> numbers(const char* key, bool required = true) const {
    cv::FileNode n = node(key);
    if (n.empty()) {
      if (required) throw Error(path + ": missing '" + key + "'");
      return {};
    }
    std::size_t expect = 0;
    if (n.isMap()) {
      const cv::FileNode r = n["rows"], c = n["cols"];
      if (!r.empty() && !c.empty()) {
        const double rv = number(r, std::string(key) + ".rows");
        const double cvv = number(c, std::string(key) + ".cols");
        if (rv < 0 || cvv < 0 || rv > 1e4 || cvv > 1e4 || rv != std::floor(rv) || cvv != std::floor(cvv))
          throw Error(path + ": '" + key + "' rows/cols must be small non-negative integers");
        expect = static_cast<std::size_t>(rv * cvv);
      }
      n = n["data"];
      if (n.empty()) throw Error(path + ": '" + key + "' has no 'data'");
    }
    if (!n.isSeq()) throw Error(path + ": '" + key + "' is not a list of numbers");
    std::vector<double> out;
    int i = 0;
    for (const cv::FileNode& x : n) out.push_back(number(x, std::string(key) + "[" + std::to_string(i++) + "]"));
    if (expect && out.size() != expect)
      throw Error(path + ": '" + key + "' has " + std::to_string(out.size()) +
                  " values, rows x cols = " + std::to_string(expect));
    return out;
  }
};

void setDistortion(const std::string& path, const char* key, const std::vector<double>& d,
                   PinholeCamera* c) {
  if (d.empty()) return;
  if (d.size() < 4 || d.size() > 14)
    throw Error(path + ": '" + key + "' has " + std::to_string(d.size()) +
                " values; Brown-Conrady has 4 or 5 (k1 k2 p1 p2 [k3]), OpenCV's 8, 12, 14");
  c->k1 = d[0];
  c->k2 = d[1];
  c->p1 = d[2];
  c->p2 = d[3];
  c->k3 = d.size() > 4 ? d[4] : 0.0;
  for (std::size_t i = 5; i < d.size(); ++i)
    if (d[i] != 0.0)
      throw Error(path + ": '" + key + "' value " + std::to_string(i + 1) +
                  " is not 0: only Brown-Conrady k1 k2 p1 p2 k3 is supported (rational and "
                  "thin-prism terms are not)");
}

PinholeCamera finish(const std::string& path, const PinholeCamera& c) {
  std::string why;
  if (!c.IsValid(&why)) throw Error(path + ": " + why);
  return c;
}

PinholeCamera readRos(const Yaml& y) {
  PinholeCamera c;
  c.width = y.size("image_width");
  c.height = y.size("image_height");
  checkDistortionModel(y.path, y.text("distortion_model"));
  const std::vector<double> K = y.numbers("camera_matrix");
  if (K.size() != 9) throw Error(y.path + ": 'camera_matrix' must have 9 values (3x3)");
  if (K[1] != 0.0 || K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 || K[8] != 1.0)
    throw Error(y.path + ": 'camera_matrix' must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
  c.fx = K[0];
  c.cx = K[2];
  c.fy = K[4];
  c.cy = K[5];
  setDistortion(y.path, "distortion_coefficients", y.numbers("distortion_coefficients", false), &c);
  return finish(y.path, c);
}

PinholeCamera readEuroc(const Yaml& y) {
  const std::string model = y.text("camera_model");
  if (!model.empty() && lower(model) != "pinhole")
    throw Error(y.path + ": camera model '" + model + "' is not supported (pinhole only)");
  checkDistortionModel(y.path, y.text("distortion_model"));
  PinholeCamera c;
  const std::vector<double> res = y.numbers("resolution");
  if (res.size() != 2 || res[0] <= 0 || res[1] <= 0 || res[0] != std::floor(res[0]) ||
      res[1] != std::floor(res[1]) || res[0] > 1e6 || res[1] > 1e6)
    throw Error(y.path + ": 'resolution' must be [width, height] in pixels");
  c.width = static_cast<int>(res[0]);
  c.height = static_cast<int>(res[1]);
  const std::vector<double> in = y.numbers("intrinsics");
  if (in.size() != 4) throw Error(y.path + ": 'intrinsics' must be [fu, fv, cu, cv]");
  c.fx = in[0];
  c.fy = in[1];
  c.cx = in[2];
  c.cy = in[3];
  setDistortion(y.path, "distortion_coefficients", y.numbers("distortion_coefficients", false), &c);
  return finish(y.path, c);
}

}  // namespace

std::string calibrationFormat(const std::string& path) {
  const std::string text = readText(path);
  if (startsWithKey(text, "P0:") || startsWithKey(text, "P_rect_00:")) return "kitti";
  if (text.find("intrinsics") != std::string::npos && text.find("resolution") != std::string::npos)
    return "euroc";
  if (text.find("opencv-matrix") != std::string::npos) return "opencv";
  if (text.find("camera_matrix") != std::string::npos) return "ros";
  return "";
}

PinholeCamera readCameraCalibration(const std::string& path, int width, int height) {
  const std::string f = calibrationFormat(path);
  if (f == "kitti") {
    const detail::KittiCalibFile k = detail::KittiCalibFile::read(path);
    if (k.has("P0")) {
      if (width <= 0 || height <= 0)
        throw Error(path + ": a KITTI calib.txt has no image size: give it (the images' size)");
      return k.cameraFromProjection("P0", width, height);
    }
    const std::vector<double> s = k.numbers("S_rect_00", 2);
    if (s[0] <= 0 || s[1] <= 0 || s[0] > 1e6 || s[1] > 1e6 || s[0] != std::floor(s[0]) ||
        s[1] != std::floor(s[1]))
      throw Error(fileLineMessage(path, k.line("S_rect_00"), "S_rect_00 must be a positive size"));
    return k.cameraFromProjection("P_rect_00", static_cast<int>(s[0]), static_cast<int>(s[1]));
  }
  if (f.empty())
    throw Error(path + ": not a camera calibration Monoscope can read (OpenCV FileStorage, ROS "
                       "camera_calibration YAML, EuRoC sensor.yaml, KITTI calib.txt)");
  try {
    if (f == "opencv") {
      // Refuse a fisheye calibration saved by OpenCV's calibration sample before reading it.
      detail::checkYamlTopLevelLayoutOfFile(path);
      cv::FileStorage fs(path, cv::FileStorage::READ);
      const cv::FileNode fm = fs["fisheye_model"];
      if (!fm.empty() && (fm.isInt() || fm.isReal()) && fm.real() != 0)
        throw Error(path + ": 'fisheye_model' is set: the fisheye (equidistant) model is not "
                           "supported; rectify the images first");
      const cv::FileNode dm = fs["distortion_model"];
      if (!dm.empty() && dm.isString()) checkDistortionModel(path, dm.string());
      return PinholeCamera::readOpenCvCalibration(path);
    }
    std::string text = readText(path);
    // OpenCV wants its own directive "%YAML:1.0" first; a standard "%YAML 1.x" line goes.
    if (text.rfind("%YAML", 0) == 0 && text.rfind("%YAML:1.", 0) != 0)
      text.erase(0, text.find('\n') == std::string::npos ? text.size() : text.find('\n') + 1);
    if (text.rfind("%YAML", 0) != 0) text = "%YAML:1.0\n" + text;
    detail::checkYamlTopLevelLayout(path, text);
    Yaml y;
    y.path = path;
    if (!y.fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML))
      throw Error(path + ": cannot parse as YAML");
    return f == "ros" ? readRos(y) : readEuroc(y);
  } catch (const Error&) {
    throw;
  } catch (const cv::Exception& e) {
    throw Error(path + ": not a readable " + f + " calibration (" + e.msg + ")");
  } catch (const std::exception& e) {
    // OpenCV's YAML parser lets the standard library's exceptions through (a std::length_error
    // from a malformed key, found by fuzz_calibration).
    throw Error(path + ": not a readable " + f + " calibration (" + e.what() + ")");
  }
}

}  // namespace monoscope
