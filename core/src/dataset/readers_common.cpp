#include "dataset/readers_common.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>

#include "monoscope/error.h"

namespace monoscope::detail {

std::optional<Pose2> interpolatePose(const std::vector<TimedPose>& track, double t,
                                     double maxGap_s) {
  if (track.empty() || t < track.front().t || t > track.back().t) return std::nullopt;
  auto it = std::lower_bound(track.begin(), track.end(), t,
                             [](const TimedPose& p, double v) { return p.t < v; });
  if (it->t == t) return it->pose;
  const TimedPose& b = *it;
  const TimedPose& a = *(it - 1);
  if (b.t - a.t > maxGap_s) return std::nullopt;
  const double u = (t - a.t) / (b.t - a.t);
  return Pose2(a.pose.x + u * (b.pose.x - a.pose.x), a.pose.y + u * (b.pose.y - a.pose.y),
               wrapTwoPi(a.pose.beta + u * wrapPi(b.pose.beta - a.pose.beta)));
}

int fieldInt(const std::string& path, const TextRow& r, std::size_t i, const char* what) {
  const long long v = fieldInteger(path, r, i, what);
  if (v < INT_MIN || v > INT_MAX)
    throw Error(fileLineMessage(path, r.line,
                                std::string(what) + " " + std::to_string(v) +
                                    " is out of range: must be in [-2147483648, 2147483647]"));
  return static_cast<int>(v);
}

void checkFramesFromSpan(const std::string& path, const std::string& lines, double frames,
                         double t0, double t1, double rate_hz) {
  if (std::isfinite(frames) && frames <= kMaxFramesFromTimeSpan) return;
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%s: %s: the log spans %.6f .. %.6f s (%.6g s), which at %g Hz makes %.4g frames, "
                "above the limit of %.0f (a timestamp far off? see docs/log-format.md)",
                path.c_str(), lines.c_str(), t0, t1, t1 - t0, rate_hz, frames,
                kMaxFramesFromTimeSpan);
  throw Error(buf);
}

void checkImageSize(const std::string& listPath, long line, const std::string& image,
                    const PinholeCamera& camera, bool refuse, std::vector<std::string>* warn) {
  cv::Mat img;
  try {
    img = cv::imread(image, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(fileLineMessage(listPath, line, image + ": cannot read the image (" + e.msg + ")"));
  }
  if (img.empty()) throw Error(fileLineMessage(listPath, line, image + ": not a readable image"));
  if (img.cols == camera.width && img.rows == camera.height) return;
  const std::string msg = image + " is " + std::to_string(img.cols) + "x" +
                          std::to_string(img.rows) + " pixels, but the camera is " +
                          std::to_string(camera.width) + "x" + std::to_string(camera.height);
  if (refuse)
    throw Error(fileLineMessage(listPath, line, msg + ": the calibration does not fit the images"));
  warn->push_back(fileLineMessage(listPath, line, msg + ": its assumed intrinsics do not fit"));
}

}  // namespace monoscope::detail
