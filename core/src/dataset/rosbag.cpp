// ROS 1 bags (format 2.0) through Debian's librosbag-storage: the container (chunks, bz2/lz4
// compression, the index, connections) is the library's; the five message types are decoded
// by rosbag_messages.cpp with every length checked. docs/log-format.md, "ROS 1 bags".
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>

#include <console_bridge/console.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "dataset/readers_common.h"
#include "dataset/rosbag_messages.h"
#include "dataset/rosbag_structure.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/odometry.h"

namespace monoscope {

namespace {

namespace r1 = detail::ros1;

// Limits on sizes read from the bag, checked before anything is allocated from them.
constexpr std::uint32_t kMaxMessageBytes = 256u << 20;  // one message (a raw 8K RGBA frame: 133 MB)
constexpr std::uint32_t kMaxImageSide = 100000;          // px
constexpr double kMaxImagePixels = 1e8;                  // width x height

enum class Kind { Image, Compressed, CameraInfo, Odometry, Tf, Other };

struct Topic {
  std::string name, type, md5;
  Kind kind = Kind::Other;
  std::size_t count = 0;
  bool md5_ok = true;
  std::string role;  // what the reader read it as, for the listing
};

Kind kindOf(const std::string& type, std::string* md5) {
  namespace mt = ros::message_traits;
  if (type == "sensor_msgs/Image") return *md5 = mt::MD5Sum<sensor_msgs::Image>::value(), Kind::Image;
  if (type == "sensor_msgs/CompressedImage")
    return *md5 = mt::MD5Sum<sensor_msgs::CompressedImage>::value(), Kind::Compressed;
  if (type == "sensor_msgs/CameraInfo")
    return *md5 = mt::MD5Sum<sensor_msgs::CameraInfo>::value(), Kind::CameraInfo;
  if (type == "nav_msgs/Odometry") return *md5 = mt::MD5Sum<nav_msgs::Odometry>::value(), Kind::Odometry;
  // tf/tfMessage is the same definition under tf's old name.
  if (type == "tf2_msgs/TFMessage" || type == "tf/tfMessage")
    return *md5 = mt::MD5Sum<tf2_msgs::TFMessage>::value(), Kind::Tf;
  return Kind::Other;
}

// beta = 0 faces +y, counter-clockwise; ROS (REP 103) yaw is 0 along +x: beta = yaw - pi/2.
Pose2 planarPose(const r1::Pose3& p, const std::string& where) {
  const double n = std::sqrt(p.qx * p.qx + p.qy * p.qy + p.qz * p.qz + p.qw * p.qw);
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !(n > 1e-6) || !std::isfinite(n))
    throw Error(where + ": the position is not finite or the quaternion is not a rotation");
  const double x = p.qx / n, y = p.qy / n, z = p.qz / n, w = p.qw / n;
  const double yaw = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  return Pose2(p.x, p.y, wrapTwoPi(yaw - M_PI / 2));
}

// The serialized bytes of one message, its size checked first.
std::vector<std::uint8_t> messageBytes(const rosbag::MessageInstance& m, const std::string& where) {
  const std::uint32_t n = m.size();
  if (n > kMaxMessageBytes)
    throw Error(where + ": a message of " + std::to_string(n) + " bytes (the limit is " +
                std::to_string(kMaxMessageBytes) + ")");
  std::vector<std::uint8_t> b(n);
  ros::serialization::OStream s(b.data(), n);
  m.write(s);
  return b;
}

// Decodes one message with `decode`; a decoding error becomes an Error naming `where`.
template <class D>
auto decodeMessage(const rosbag::MessageInstance& m, const std::string& where, D&& decode) {
  try {
    return decode(messageBytes(m, where));
  } catch (const r1::DecodeError& e) {
    throw Error(where + ": " + e.what());
  }
}

// Raw encodings read, with OpenCV's type and bytes per pixel.
bool rawEncoding(const std::string& e, int* type, int* bpp) {
  if (e == "mono8" || e == "8UC1") return *type = CV_8UC1, *bpp = 1, true;
  if (e == "mono16" || e == "16UC1") return *type = CV_16UC1, *bpp = 2, true;
  if (e == "bgr8" || e == "rgb8" || e == "8UC3") return *type = CV_8UC3, *bpp = 3, true;
  if (e == "bgra8" || e == "rgba8" || e == "8UC4") return *type = CV_8UC4, *bpp = 4, true;
  return false;
}

void checkSize(std::uint32_t w, std::uint32_t h, const std::string& where) {
  if (w == 0 || h == 0 || w > kMaxImageSide || h > kMaxImageSide ||
      static_cast<double>(w) * h > kMaxImagePixels)
    throw Error(where + ": image size " + std::to_string(w) + "x" + std::to_string(h) +
                " is empty or above the limit (" + std::to_string(kMaxImageSide) +
                " px a side, 1e8 pixels)");
}

// A raw image's layout, checked without decoding.
void checkRaw(const r1::Image& m, const std::string& where) {
  int type = 0, bpp = 0;
  if (!rawEncoding(m.encoding, &type, &bpp))
    throw Error(where + ": image encoding '" + m.encoding +
                "' is not supported (mono8, mono16, rgb8, bgr8, rgba8, bgra8, 8UC1, 16UC1, 8UC3, "
                "8UC4)");
  checkSize(m.width, m.height, where);
  if (static_cast<std::uint64_t>(m.step) < static_cast<std::uint64_t>(m.width) * bpp ||
      static_cast<std::uint64_t>(m.step) * m.height > m.data_size)
    throw Error(where + ": step " + std::to_string(m.step) + " and height " +
                std::to_string(m.height) + " do not fit " + std::to_string(m.data_size) +
                " data bytes of a " + std::to_string(m.width) + " px wide '" + m.encoding +
                "' image");
}

// 8-bit grey or BGR, as Dataset::image returns.
cv::Mat toGreyOrBgr(cv::Mat img, const std::string& rgbOrder) {
  if (img.depth() == CV_16U) {
    cv::Mat c;
    img.convertTo(c, CV_8U, 1.0 / 256.0);
    img = c;
  } else if (img.depth() != CV_8U) {
    cv::Mat c;
    img.convertTo(c, CV_8U);
    img = c;
  }
  cv::Mat out;
  if (img.channels() == 3 && rgbOrder == "rgb") cv::cvtColor(img, out, cv::COLOR_RGB2BGR);
  else if (img.channels() == 4 && rgbOrder == "rgb") cv::cvtColor(img, out, cv::COLOR_RGBA2BGR);
  else if (img.channels() == 4) cv::cvtColor(img, out, cv::COLOR_BGRA2BGR);
  else if (img.channels() == 2) cv::extractChannel(img, out, 0);
  else out = img.clone();
  return out;
}

// Decodes one image message; `where` names the bag, the topic and the message.
cv::Mat decodeImage(const std::vector<std::uint8_t>& b, bool compressed, const std::string& where) {
  try {
    if (compressed) {
      const r1::CompressedImage m = r1::decodeCompressedImage(b);
      cv::Mat img;
      if (m.data_size > 0)
        img = cv::imdecode(cv::Mat(1, static_cast<int>(m.data_size), CV_8UC1,
                                   const_cast<std::uint8_t*>(m.data)),
                           cv::IMREAD_UNCHANGED);
      if (img.empty())
        throw Error(where + ": cannot decode the compressed image (format '" + m.format + "', " +
                    std::to_string(m.data_size) + " bytes)");
      checkSize(static_cast<std::uint32_t>(img.cols), static_cast<std::uint32_t>(img.rows), where);
      return toGreyOrBgr(img, "bgr");
    }
    const r1::Image m = r1::decodeImage(b);
    checkRaw(m, where);
    int type = 0, bpp = 0;
    rawEncoding(m.encoding, &type, &bpp);
    cv::Mat view(static_cast<int>(m.height), static_cast<int>(m.width), type,
                 const_cast<std::uint8_t*>(m.data), m.step);
    if (bpp == 2 && m.is_bigendian) {
      cv::Mat c = view.clone();
      for (int r = 0; r < c.rows; ++r) {
        auto* p = c.ptr<std::uint16_t>(r);
        for (int i = 0; i < c.cols; ++i) p[i] = static_cast<std::uint16_t>(p[i] >> 8 | p[i] << 8);
      }
      view = c;
    }
    const bool rgb = m.encoding == "rgb8" || m.encoding == "rgba8";
    return toGreyOrBgr(view, rgb ? "rgb" : "bgr");
  } catch (const r1::DecodeError& e) {
    throw Error(where + ": " + e.what());
  } catch (const cv::Exception& e) {
    throw Error(where + ": cannot decode the image (" + e.msg + ")");
  }
}

// The dataset: frames, camera and tracks in a MemoryDataset; the images stay in the bag and are
// read when shown (the bag is kept open; reads are serialized).
class RosbagDataset final : public Dataset {
 public:
  std::unique_ptr<MemoryDataset> mem = std::make_unique<MemoryDataset>();
  std::unique_ptr<rosbag::Bag> bag = std::make_unique<rosbag::Bag>();
  std::vector<rosbag::MessageInstance> images;  // frame k's message
  std::vector<std::size_t> message_index;       // its index on the topic (0-based)
  std::string topic;
  bool compressed = false;

  const DatasetInfo& info() const override { return mem->info(); }
  std::size_t size() const override { return mem->size(); }
  const Frame& frame(std::size_t k) const override { return mem->frame(k); }
  const std::optional<PinholeCamera>& camera() const override { return mem->camera(); }
  const CameraMount& mount() const override { return mem->mount(); }
  const std::optional<BearingSensor>& bearingSensor() const override { return mem->bearingSensor(); }
  const std::optional<LandmarkMap>& landmarks() const override { return mem->landmarks(); }
  const std::vector<TimedPose>& groundTruthTrack() const override { return mem->groundTruthTrack(); }
  const std::vector<std::string>& warnings() const override { return mem->warnings(); }

  std::string where(std::size_t k) const {
    return mem->info().source + ": topic " + topic + " message " + std::to_string(message_index[k]);
  }

  // Frame k's image, checked against the camera's size.
  cv::Mat load(std::size_t k) const {
    std::vector<std::uint8_t> b;
    try {
      b = messageBytes(images[k], where(k));
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      throw Error(where(k) + ": cannot read the message (" + e.what() + ")");
    }
    cv::Mat img = decodeImage(b, compressed, where(k));
    if (camera() && (img.cols != camera()->width || img.rows != camera()->height))
      throw Error(where(k) + ": the image is " + std::to_string(img.cols) + "x" +
                  std::to_string(img.rows) + " pixels, but the camera (CameraInfo) is " +
                  std::to_string(camera()->width) + "x" + std::to_string(camera()->height));
    return img;
  }

  cv::Mat image(std::size_t k) const override {
    frame(k);  // the range check
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = cache_.begin(); it != cache_.end(); ++it)
      if (it->first == k) {
        auto e = *it;
        cache_.erase(it);
        cache_.push_back(e);
        return e.second;
      }
    cv::Mat img = load(k);
    cache_.emplace_back(k, img);
    while (cache_.size() > 8) cache_.erase(cache_.begin());
    return img;
  }

 private:
  mutable std::mutex mutex_;  // the bag's reads and the cache
  mutable std::vector<std::pair<std::size_t, cv::Mat>> cache_;
};

// Every message of one topic, in the bag's (record time) order.
template <class F>
void forEachMessage(rosbag::Bag& bag, const Topic& t, F&& f) {
  rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{t.name}));
  std::size_t i = 0;
  for (const rosbag::MessageInstance& m : view) f(m, i++);
}

// The topic of one kind the parameter picks: k >= 1 the k-th listed, 0 the only one (or the
// `prefer` one among several), -1 none.
const Topic* chooseTopic(const std::string& path, const std::vector<const Topic*>& cands,
                         long long k, const char* param, const char* what, bool required,
                         const std::string& prefer = "") {
  auto list = [&] {
    std::string s;
    for (std::size_t i = 0; i < cands.size(); ++i)
      s += (i ? ", " : "") + std::to_string(i + 1) + " = " + cands[i]->name + " (" +
           cands[i]->type + ")";
    return s;
  };
  if (k < 0) return nullptr;
  if (k > 0) {
    if (static_cast<std::size_t>(k) > cands.size())
      throw Error(path + ": " + param + " = " + std::to_string(k) + ", but the bag has " +
                  std::to_string(cands.size()) + " " + what + " topics" +
                  (cands.empty() ? "" : ": " + list()));
    return cands[static_cast<std::size_t>(k - 1)];
  }
  if (cands.size() == 1) return cands[0];
  if (cands.empty()) {
    if (required) throw Error(path + ": the bag has no " + std::string(what) + " topic");
    return nullptr;
  }
  for (const Topic* t : cands)
    if (!prefer.empty() && t->name == prefer) return t;
  throw Error(path + ": " + std::to_string(cands.size()) + " " + what + " topics (" + list() +
              "): set " + param + " to the number of the one to read");
}

void requireDefinition(const std::string& path, const Topic& t) {
  std::string md5;
  kindOf(t.type, &md5);
  if (!t.md5_ok)
    throw Error(path + ": topic " + t.name + " has type " + t.type + " with MD5 sum " + t.md5 +
                ", not the definition Monoscope reads (" + md5 + ")");
}

// The CameraInfo as a camera; distortion plumb_bob or rational_polynomial with zero rational
// terms (Brown-Conrady), equidistant and other models refused by name.
PinholeCamera cameraFromInfo(const r1::CameraInfo& ci, const std::string& where) {
  const std::string& model = ci.distortion_model;
  if (model == "equidistant" || model == "fisheye")
    throw Error(where + ": distortion model '" + model +
                "' (equidistant fisheye) is not supported: Monoscope's camera is a pinhole with "
                "Brown-Conrady (plumb_bob) distortion; rectify the images first");
  if (!model.empty() && model != "plumb_bob" && model != "rational_polynomial")
    throw Error(where + ": distortion model '" + model +
                "' is not supported (plumb_bob, rational_polynomial with k4..k6 = 0)");
  checkSize(ci.width, ci.height, where);
  PinholeCamera c;
  c.width = static_cast<int>(ci.width);
  c.height = static_cast<int>(ci.height);
  const double* K = ci.K;
  if (K[1] != 0.0 || K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 || K[8] != 1.0)
    throw Error(where + ": K must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
  c.fx = K[0];
  c.fy = K[4];
  c.cx = K[2];
  c.cy = K[5];
  const auto& D = ci.D;
  if (!D.empty()) {
    if (D.size() < 4)
      throw Error(where + ": D has " + std::to_string(D.size()) + " values (k1 k2 p1 p2 [k3 ...])");
    c.k1 = D[0];
    c.k2 = D[1];
    c.p1 = D[2];
    c.p2 = D[3];
    c.k3 = D.size() > 4 ? D[4] : 0.0;
    for (std::size_t i = 5; i < D.size(); ++i)
      if (D[i] != 0.0)
        throw Error(where + ": D value " + std::to_string(i + 1) + " (" + model +
                    ") is not 0: only Brown-Conrady k1 k2 p1 p2 k3 is supported");
  }
  std::string why;
  if (!c.IsValid(&why)) throw Error(where + ": " + why);
  return c;
}

struct TfPair {
  std::string parent, child;
  std::vector<std::pair<r1::Stamp, r1::Pose3>> samples;
};

std::unique_ptr<Dataset> readBag(const std::string& path, const DatasetOptions& o) {
  auto ds = std::make_unique<RosbagDataset>();
  MemoryDataset& mem = *ds->mem;
  auto& warn = mem.warning_list;
  auto& contents = mem.info_.contents;
  // The container is checked before librosbag reads it (rosbag_structure.h).
  r1::checkBagStructure(path);
  ds->bag->open(path, rosbag::bagmode::Read);

  // Topics: type, MD5 sum and message count of each (a topic with two types is refused).
  std::map<std::string, Topic> topics;
  {
    rosbag::View all(*ds->bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      auto [it, fresh] = topics.try_emplace(c->topic);
      Topic& t = it->second;
      if (!fresh && (t.type != c->datatype || t.md5 != c->md5sum))
        throw Error(path + ": topic " + c->topic + " has two types (" + t.type + " and " +
                    c->datatype + ")");
      t.name = c->topic;
      t.type = c->datatype;
      t.md5 = c->md5sum;
      std::string md5;
      t.kind = kindOf(t.type, &md5);
      t.md5_ok = t.kind == Kind::Other || md5 == t.md5 || t.md5 == "*";
    }
  }
  if (topics.empty()) throw Error(path + ": the bag is empty (no topics, no messages)");
  for (auto& [name, t] : topics) {
    rosbag::View v(*ds->bag, rosbag::TopicQuery(std::vector<std::string>{name}));
    t.count = v.size();
  }
  std::vector<const Topic*> imageTopics, odoTopics, infoTopics, tfTopics;
  for (const auto& [name, t] : topics) {
    if (t.kind == Kind::Image || t.kind == Kind::Compressed) imageTopics.push_back(&t);
    if (t.kind == Kind::Odometry) odoTopics.push_back(&t);
    if (t.kind == Kind::CameraInfo) infoTopics.push_back(&t);
    if (t.kind == Kind::Tf) tfTopics.push_back(&t);
  }
  auto listTopics = [&] {
    std::string s;
    for (const auto& [name, t] : topics) s += (s.empty() ? "" : ", ") + name + " (" + t.type + ")";
    return s;
  };
  if (imageTopics.empty())
    throw Error(path + ": no image topic (sensor_msgs/Image or sensor_msgs/CompressedImage); "
                       "the bag has " + listTopics());
  const Topic* img = chooseTopic(path, imageTopics, o.data_bag_image_topic,
                                 "data_bag_image_topic", "image", true);
  requireDefinition(path, *img);
  const std::string imageNs = img->name.substr(0, img->name.rfind('/') + 1);
  const Topic* info = chooseTopic(path, infoTopics, o.data_bag_camera_info_topic,
                                  "data_bag_camera_info_topic", "sensor_msgs/CameraInfo", false,
                                  imageNs + "camera_info");
  const Topic* odo = chooseTopic(path, odoTopics, o.data_bag_odometry_topic,
                                 "data_bag_odometry_topic", "nav_msgs/Odometry", false);
  ds->topic = img->name;
  ds->compressed = img->kind == Kind::Compressed;

  // Camera: the first CameraInfo; later ones that differ are reported.
  if (info) {
    requireDefinition(path, *info);
    std::optional<r1::CameraInfo> first;
    std::size_t differ = 0;
    forEachMessage(*ds->bag, *info, [&](const rosbag::MessageInstance& m, std::size_t i) {
      const std::string where = path + ": topic " + info->name + " message " + std::to_string(i);
      const r1::CameraInfo ci = decodeMessage(m, where, r1::decodeCameraInfo);
      if (!first) {
        mem.camera_ = cameraFromInfo(ci, where);
        if (ci.binning_x > 1 || ci.binning_y > 1 || ci.roi_width || ci.roi_height)
          warn.push_back(where + ": binning or a region of interest is set; the images are read "
                                 "as they are, with K and D unchanged");
        first = ci;
      } else if (ci.width != first->width || ci.height != first->height ||
                 !std::equal(std::begin(ci.K), std::end(ci.K), std::begin(first->K)) ||
                 ci.D != first->D) {
        ++differ;
      }
    });
    if (!first) warn.push_back(path + ": topic " + info->name + " has no messages: no camera");
    if (differ)
      warn.push_back(path + ": topic " + info->name + ": " + std::to_string(differ) +
                     " CameraInfo messages differ from the first, which is used");
  } else {
    warn.push_back(path + ": no sensor_msgs/CameraInfo read: the dataset has no camera");
  }
  CameraMount mount;
  mount.height_m = o.data_camera_height_m;
  mount.pitch_rad = o.data_camera_pitch_rad;
  mem.mount_ = mount;

  // Odometry: (stamp, planar pose), sorted by stamp; repeated stamps keep the first.
  std::vector<std::pair<long long, Pose2>> odom;
  if (odo) {
    requireDefinition(path, *odo);
    forEachMessage(*ds->bag, *odo, [&](const rosbag::MessageInstance& m, std::size_t i) {
      const std::string where = path + ": topic " + odo->name + " message " + std::to_string(i);
      const r1::Odometry od = decodeMessage(m, where, r1::decodeOdometry);
      r1::Stamp s = od.header.stamp;
      if (s.zero()) s = {m.getTime().sec, m.getTime().nsec};
      odom.emplace_back(s.ns(), planarPose(od.pose, where));
    });
    std::stable_sort(odom.begin(), odom.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    odom.erase(std::unique(odom.begin(), odom.end(),
                           [](const auto& a, const auto& b) { return a.first == b.first; }),
               odom.end());
    if (odom.empty()) warn.push_back(path + ": topic " + odo->name + " has no messages");
  }

  // tf: every parent->child pair of the tf topics, in the order first seen.
  std::vector<TfPair> pairs;
  for (const Topic* t : tfTopics) {
    if (!t->md5_ok) continue;
    forEachMessage(*ds->bag, *t, [&](const rosbag::MessageInstance& m, std::size_t i) {
      const std::string where = path + ": topic " + t->name + " message " + std::to_string(i);
      const std::vector<r1::Transform> v = decodeMessage(m, where, r1::decodeTfMessage);
      for (const auto& tr : v) {
        auto it = std::find_if(pairs.begin(), pairs.end(), [&](const TfPair& p) {
          return p.parent == tr.header.frame_id && p.child == tr.child_frame_id;
        });
        if (it == pairs.end()) {
          pairs.push_back({tr.header.frame_id, tr.child_frame_id, {}});
          it = pairs.end() - 1;
        }
        it->samples.emplace_back(tr.header.stamp, tr.pose);
      }
    });
  }
  const TfPair* truth = nullptr;
  if (o.data_bag_truth_frames > 0) {
    if (static_cast<std::size_t>(o.data_bag_truth_frames) > pairs.size())
      throw Error(path + ": data_bag_truth_frames = " + std::to_string(o.data_bag_truth_frames) +
                  ", but the bag's tf messages hold " + std::to_string(pairs.size()) +
                  " parent->child pairs (monoscope-cli dataset lists them)");
    truth = &pairs[static_cast<std::size_t>(o.data_bag_truth_frames - 1)];
  } else if (o.data_bag_truth_frames == 0 && pairs.size() == 1) {
    truth = &pairs[0];
  } else if (o.data_bag_truth_frames == 0 && pairs.size() > 1) {
    warn.push_back(path + ": " + std::to_string(pairs.size()) +
                   " tf parent->child pairs: none is taken as ground truth (data_bag_truth_frames "
                   "picks one)");
  }
  if (truth) {
    const std::string where = path + ": tf " + truth->parent + " -> " + truth->child;
    std::vector<std::pair<long long, Pose2>> g;
    for (const auto& [s, p] : truth->samples) g.emplace_back(s.ns(), planarPose(p, where));
    std::stable_sort(g.begin(), g.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    g.erase(std::unique(g.begin(), g.end(),
                        [](const auto& a, const auto& b) { return a.first == b.first; }),
            g.end());
    for (const auto& [ns, p] : g) mem.ground_truth_track.push_back({ns * 1e-9, p});
  }

  // Frames: one per image message, at its header stamp (the record time when the stamp is 0),
  // sorted by stamp; an image whose stamp repeats is dropped.
  struct Shot {
    long long ns;
    std::size_t index;  // on the topic, and into msgs
  };
  std::vector<Shot> shots;
  std::vector<rosbag::MessageInstance> msgs;  // not assignable: shots sort indices into it
  std::size_t zeroStamps = 0;
  forEachMessage(*ds->bag, *img, [&](const rosbag::MessageInstance& m, std::size_t i) {
    const std::string where = path + ": topic " + img->name + " message " + std::to_string(i);
    const std::vector<std::uint8_t> b = messageBytes(m, where);
    r1::Stamp s;
    try {
      if (ds->compressed) {
        s = r1::decodeCompressedImage(b).header.stamp;
      } else {
        const r1::Image im = r1::decodeImage(b);
        checkRaw(im, where);
        s = im.header.stamp;
        if (mem.camera_ && (static_cast<int>(im.width) != mem.camera_->width ||
                            static_cast<int>(im.height) != mem.camera_->height))
          throw Error(where + ": the image is " + std::to_string(im.width) + "x" +
                      std::to_string(im.height) + " pixels, but the camera (" + info->name +
                      ") is " + std::to_string(mem.camera_->width) + "x" +
                      std::to_string(mem.camera_->height));
      }
    } catch (const r1::DecodeError& e) {
      throw Error(where + ": " + e.what());
    }
    if (s.zero()) {
      ++zeroStamps;
      s = {m.getTime().sec, m.getTime().nsec};
    }
    shots.push_back({s.ns(), i});
    msgs.push_back(m);
  });
  if (shots.empty()) throw Error(path + ": topic " + img->name + " has no messages");
  if (zeroStamps)
    warn.push_back(path + ": topic " + img->name + ": " + std::to_string(zeroStamps) +
                   " images without a header stamp: their record time is used");
  std::stable_sort(shots.begin(), shots.end(), [](const Shot& a, const Shot& b) { return a.ns < b.ns; });
  std::size_t repeated = 0, outside = 0;
  std::vector<double> odoT;
  std::vector<Pose2> odoP;
  for (const auto& [ns, p] : odom) {
    odoT.push_back(ns * 1e-9);
    odoP.push_back(p);
  }
  const long long tol = std::llround(o.data_max_time_diff_s * 1e9);
  for (std::size_t i = 0; i < shots.size(); ++i) {
    if (i > 0 && shots[i].ns == shots[i - 1].ns) {
      ++repeated;
      continue;
    }
    if (!odom.empty() && (shots[i].ns < odom.front().first - tol || shots[i].ns > odom.back().first + tol)) {
      ++outside;
      continue;
    }
    Frame f;
    f.t = shots[i].ns * 1e-9;
    f.image_path = path + ":" + img->name + "#" + std::to_string(shots[i].index);
    if (!odom.empty()) f.odometry = interpolateOdometry(odoT, odoP, f.t);
    f.ground_truth = detail::interpolatePose(mem.ground_truth_track, f.t, 0.5);
    mem.frames.push_back(std::move(f));
    ds->images.push_back(msgs[shots[i].index]);
    ds->message_index.push_back(shots[i].index);
  }
  if (repeated)
    warn.push_back(path + ": topic " + img->name + ": " + std::to_string(repeated) +
                   " images repeat an earlier stamp: dropped");
  if (outside)
    warn.push_back(path + ": topic " + img->name + ": " + std::to_string(outside) +
                   " images outside the odometry's time span (by more than data_max_time_diff_s): "
                   "dropped");
  if (mem.frames.empty())
    throw Error(path + ": no image of " + img->name + " lies within the odometry's time span (" +
                odo->name + ")");

  // The listing for `monoscope-cli dataset`.
  auto role = [&](const Topic* t, const char* what) {
    if (t) topics[t->name].role = what;
  };
  role(img, "read: the frames");
  role(info, "read: the camera");
  role(odo, "read: the odometry");
  auto number = [&](const std::vector<const Topic*>& v, const Topic& t) {
    for (std::size_t i = 0; i < v.size(); ++i)
      if (v[i] == &t) return std::to_string(i + 1);
    return std::string();
  };
  for (const auto& [name, t] : topics) {
    std::string n;
    if (t.kind == Kind::Image || t.kind == Kind::Compressed) n = "image " + number(imageTopics, t);
    if (t.kind == Kind::Odometry) n = "odometry " + number(odoTopics, t);
    if (t.kind == Kind::CameraInfo) n = "camera_info " + number(infoTopics, t);
    if (t.kind == Kind::Tf) n = "tf";
    contents.push_back("topic " + name + "  " + t.type + "  " + std::to_string(t.count) +
                       " messages" + (n.empty() ? "" : "  [" + n + "]") +
                       (t.md5_ok ? "" : "  (another definition: MD5 " + t.md5 + ")") +
                       (t.role.empty() ? "" : "  " + t.role));
  }
  for (std::size_t i = 0; i < pairs.size(); ++i)
    contents.push_back("tf pair " + std::to_string(i + 1) + "  " + pairs[i].parent + " -> " +
                       pairs[i].child + "  " + std::to_string(pairs[i].samples.size()) +
                       " transforms" + (truth == &pairs[i] ? "  read: the ground truth" : ""));

  mem.info_.format = "rosbag";
  mem.info_.source = path;
  mem.info_.name = std::filesystem::path(path).stem().string() + " " + img->name;
  if (odo && !odom.empty()) {
    mem.info_.odometry_source = "nav_msgs/Odometry " + odo->name;
  } else {
    detail::odometryFromTruth(mem, o, path, "a ROS bag without odometry",
                              truth ? path + " (tf " + truth->parent + " -> " + truth->child + ")"
                                    : path + " (no tf ground truth: data_bag_truth_frames)");
  }
  mem.finalize();
  // The first image is decoded now: a bag whose images cannot be read fails at open.
  ds->image(0);
  return ds;
}

}  // namespace

std::unique_ptr<Dataset> readRosbag(const std::string& path, const DatasetOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(path + ": not a file (a ROS bag is a file)");
  // rosbag and cpp_common log through console_bridge to stderr; core never prints: what they
  // say reaches the caller in the Error.
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  try {
    return readBag(path, o);
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw Error(path + ": not a readable ROS 1 bag (a size in it is too large to allocate)");
  } catch (const std::exception& e) {
    // rosbag::BagException and its kin, boost's and lz4/bz2's errors: the bag is damaged.
    throw Error(path + ": not a readable ROS 1 bag (" + e.what() + ")");
  }
}

}  // namespace monoscope
