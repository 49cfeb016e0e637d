// The ROS 1 messages the bag reader uses, decoded from their serialized bytes with every length
// checked against the bytes at hand (ros::serialization would resize a vector to a corrupt
// 4-byte length before looking: gigabytes from one flipped bit). Field order and types are
// those of the Debian message headers (sensor_msgs 1.13, nav_msgs 1.13, tf2_msgs 0.7); the
// reader checks each connection's MD5 sum against those headers' before decoding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace monoscope::detail::ros1 {

// A message shorter than its fields, or a length beyond the message: what() says which field.
struct DecodeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Stamp {
  std::uint32_t sec = 0, nsec = 0;
  bool zero() const { return sec == 0 && nsec == 0; }
  long long ns() const { return static_cast<long long>(sec) * 1000000000LL + nsec; }
};

struct Header {
  std::uint32_t seq = 0;
  Stamp stamp;
  std::string frame_id;
};

// sensor_msgs/Image; `data` points into the decoded bytes (valid while they are).
struct Image {
  Header header;
  std::uint32_t height = 0, width = 0, step = 0;
  std::string encoding;
  std::uint8_t is_bigendian = 0;
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
};

// sensor_msgs/CompressedImage.
struct CompressedImage {
  Header header;
  std::string format;
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
};

// sensor_msgs/CameraInfo (binning and region of interest kept for the checks).
struct CameraInfo {
  Header header;
  std::uint32_t height = 0, width = 0;
  std::string distortion_model;
  std::vector<double> D;
  double K[9] = {}, R[9] = {}, P[12] = {};
  std::uint32_t binning_x = 0, binning_y = 0;
  std::uint32_t roi_x = 0, roi_y = 0, roi_height = 0, roi_width = 0;
};

// The pose part of nav_msgs/Odometry and of a geometry_msgs/TransformStamped.
struct Pose3 {
  double x = 0, y = 0, z = 0;
  double qx = 0, qy = 0, qz = 0, qw = 1;
};

struct Odometry {
  Header header;
  std::string child_frame_id;
  Pose3 pose;
};

struct Transform {
  Header header;  // frame_id: the parent
  std::string child_frame_id;
  Pose3 pose;
};

// Each decodes one whole message; bytes left over are an error too (another definition).
Image decodeImage(const std::vector<std::uint8_t>& b);
CompressedImage decodeCompressedImage(const std::vector<std::uint8_t>& b);
CameraInfo decodeCameraInfo(const std::vector<std::uint8_t>& b);
Odometry decodeOdometry(const std::vector<std::uint8_t>& b);
std::vector<Transform> decodeTfMessage(const std::vector<std::uint8_t>& b);

}  // namespace monoscope::detail::ros1
