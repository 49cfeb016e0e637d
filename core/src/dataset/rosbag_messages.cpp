#include "dataset/rosbag_messages.h"

#include <cstring>

namespace monoscope::detail::ros1 {

namespace {

// Little-endian reads (ROS 1 serialization) over [p, end), each bounds-checked.
class Cursor {
 public:
  explicit Cursor(const std::vector<std::uint8_t>& b) : p_(b.data()), end_(b.data() + b.size()) {}

  const std::uint8_t* take(std::size_t n, const char* what) {
    if (static_cast<std::size_t>(end_ - p_) < n)
      throw DecodeError(std::string("the message ends inside '") + what + "' (" +
                        std::to_string(n) + " bytes wanted, " +
                        std::to_string(end_ - p_) + " left)");
    const std::uint8_t* q = p_;
    p_ += n;
    return q;
  }
  std::uint32_t u32(const char* what) {
    const std::uint8_t* q = take(4, what);
    return static_cast<std::uint32_t>(q[0]) | static_cast<std::uint32_t>(q[1]) << 8 |
           static_cast<std::uint32_t>(q[2]) << 16 | static_cast<std::uint32_t>(q[3]) << 24;
  }
  std::uint8_t u8(const char* what) { return *take(1, what); }
  double f64(const char* what) {
    const std::uint8_t* q = take(8, what);
    std::uint64_t u = 0;
    for (int i = 7; i >= 0; --i) u = u << 8 | q[i];
    double v;
    std::memcpy(&v, &u, sizeof v);
    return v;
  }
  std::string str(const char* what) {
    const std::uint32_t n = u32(what);
    const std::uint8_t* q = take(n, what);
    return std::string(reinterpret_cast<const char*>(q), n);
  }
  // A uint8[] field: its length, then the bytes (not copied).
  const std::uint8_t* bytes(const char* what, std::size_t* n) {
    *n = u32(what);
    return take(*n, what);
  }
  Header header() {
    Header h;
    h.seq = u32("header.seq");
    h.stamp.sec = u32("header.stamp.secs");
    h.stamp.nsec = u32("header.stamp.nsecs");
    h.frame_id = str("header.frame_id");
    return h;
  }
  Pose3 pose(bool quaternion) {
    Pose3 p;
    p.x = f64("position.x");
    p.y = f64("position.y");
    p.z = f64("position.z");
    if (quaternion) {
      p.qx = f64("orientation.x");
      p.qy = f64("orientation.y");
      p.qz = f64("orientation.z");
      p.qw = f64("orientation.w");
    }
    return p;
  }
  void skip(std::size_t n, const char* what) { take(n, what); }
  void end(const char* type) const {
    if (p_ != end_)
      throw DecodeError(std::to_string(end_ - p_) + " bytes after the last field of " + type +
                        " (another message definition?)");
  }

 private:
  const std::uint8_t* p_;
  const std::uint8_t* end_;
};

}  // namespace

Image decodeImage(const std::vector<std::uint8_t>& b) {
  Cursor c(b);
  Image m;
  m.header = c.header();
  m.height = c.u32("height");
  m.width = c.u32("width");
  m.encoding = c.str("encoding");
  m.is_bigendian = c.u8("is_bigendian");
  m.step = c.u32("step");
  m.data = c.bytes("data", &m.data_size);
  c.end("sensor_msgs/Image");
  return m;
}

CompressedImage decodeCompressedImage(const std::vector<std::uint8_t>& b) {
  Cursor c(b);
  CompressedImage m;
  m.header = c.header();
  m.format = c.str("format");
  m.data = c.bytes("data", &m.data_size);
  c.end("sensor_msgs/CompressedImage");
  return m;
}

CameraInfo decodeCameraInfo(const std::vector<std::uint8_t>& b) {
  Cursor c(b);
  CameraInfo m;
  m.header = c.header();
  m.height = c.u32("height");
  m.width = c.u32("width");
  m.distortion_model = c.str("distortion_model");
  const std::uint32_t nd = c.u32("D");
  if (nd > 64) throw DecodeError("D has " + std::to_string(nd) + " values (at most 64 read)");
  for (std::uint32_t i = 0; i < nd; ++i) m.D.push_back(c.f64("D"));
  for (double& v : m.K) v = c.f64("K");
  for (double& v : m.R) v = c.f64("R");
  for (double& v : m.P) v = c.f64("P");
  m.binning_x = c.u32("binning_x");
  m.binning_y = c.u32("binning_y");
  m.roi_x = c.u32("roi.x_offset");
  m.roi_y = c.u32("roi.y_offset");
  m.roi_height = c.u32("roi.height");
  m.roi_width = c.u32("roi.width");
  c.u8("roi.do_rectify");
  c.end("sensor_msgs/CameraInfo");
  return m;
}

Odometry decodeOdometry(const std::vector<std::uint8_t>& b) {
  Cursor c(b);
  Odometry m;
  m.header = c.header();
  m.child_frame_id = c.str("child_frame_id");
  m.pose = c.pose(true);
  c.skip(36 * 8, "pose.covariance");
  c.skip((6 + 36) * 8, "twist");
  c.end("nav_msgs/Odometry");
  return m;
}

std::vector<Transform> decodeTfMessage(const std::vector<std::uint8_t>& b) {
  Cursor c(b);
  const std::uint32_t n = c.u32("transforms");
  // Each transform takes at least 12 + 4 + 4 + 56 bytes: a count beyond the message is refused
  // before anything is reserved.
  if (static_cast<std::size_t>(n) > b.size() / 76)
    throw DecodeError("transforms: " + std::to_string(n) + " entries do not fit in " +
                      std::to_string(b.size()) + " bytes");
  std::vector<Transform> v(n);
  for (Transform& t : v) {
    t.header = c.header();
    t.child_frame_id = c.str("child_frame_id");
    t.pose = c.pose(true);
  }
  c.end("tf2_msgs/TFMessage");
  return v;
}

}  // namespace monoscope::detail::ros1
