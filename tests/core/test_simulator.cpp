// Simulator: determinism (seed, threads), the native log it writes, rendering geometry
// consistent with the camera model, ground-truth landmarks that are the same texture point in
// different frames, the odometry bias, textures (photographs or the procedural fallback), the
// demo cache, and the CLI command. Small images and few frames keep it fast.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/simulator.h"
#include "test_support.h"

using namespace monoscope;
namespace fs = std::filesystem;

namespace {

SimulatorOptions small() {
  SimulatorOptions o;
  o.sim_frames = 12;
  o.sim_width = 160;
  o.sim_height = 120;
  o.sim_landmarks = 60;
  return o;
}

bool sameFile(const std::string& a, const std::string& b) {
  return test::readFile(a) == test::readFile(b) && !test::readFile(a).empty();
}

}  // namespace

TEST(Simulator, DeterministicForASeedAndIndependentOfThreads) {
  SimulatorOptions o = small();
  const std::string a = test::tempDir("sim-a"), b = test::tempDir("sim-b"), c = test::tempDir("sim-c");
  o.sim_threads = 2;
  simulateLog(o, a);
  o.sim_threads = 1;
  simulateLog(o, b);
  for (const char* f : {"odometry.txt", "groundtruth.txt", "bearings.txt", "landmarks.txt",
                        "manifest.txt", "images.txt", "images/000000.png", "images/000011.png"})
    EXPECT_TRUE(sameFile(a + "/" + f, b + "/" + f)) << f;
  o.seed = 43;
  simulateLog(o, c);
  EXPECT_FALSE(sameFile(a + "/odometry.txt", c + "/odometry.txt"));
  EXPECT_FALSE(sameFile(a + "/images/000005.png", c + "/images/000005.png"));  // noise differs
  EXPECT_TRUE(sameFile(a + "/groundtruth.txt", c + "/groundtruth.txt"));       // same path
}

TEST(Simulator, WritesANativeLogWithGroundTruth) {
  SimulatorOptions o = small();
  const std::string dir = test::tempDir("sim-log");
  const SimulatedLog log = simulateLog(o, dir);
  EXPECT_EQ(log.frames, 12u);
  EXPECT_EQ(log.landmarks, 60u);
  const auto d = openDataset(dir);
  ASSERT_EQ(d->size(), 12u);
  EXPECT_TRUE(d->info().has_images && d->info().has_ground_truth && d->info().has_bearings);
  ASSERT_TRUE(d->camera());
  EXPECT_EQ(d->camera()->width, 160);
  EXPECT_DOUBLE_EQ(d->mount().height_m, o.sim_camera_height_m);
  ASSERT_TRUE(d->landmarks());
  EXPECT_EQ(d->landmarks()->size(), 60u);
  const cv::Mat img = d->image(3);
  ASSERT_EQ(img.cols, 160);
  ASSERT_EQ(img.rows, 120);
  EXPECT_TRUE(d->warnings().empty()) << d->warnings().front();
  // Ground truth: equally spaced along the path at speed / rate.
  const double step = o.sim_speed_mps / o.sim_frame_rate_hz;
  for (std::size_t k = 1; k < d->size(); ++k) {
    const Pose2 p = *d->frame(k - 1).ground_truth, q = *d->frame(k).ground_truth;
    EXPECT_NEAR(std::hypot(q.x - p.x, q.y - p.y), step, 1e-3);
    EXPECT_NEAR(d->frame(k).t - d->frame(k - 1).t, 1.0 / o.sim_frame_rate_hz, 1e-12);
  }
  // Bearings: each matches the ground-truth geometry within the noise.
  const BearingSensor bs = *d->bearingSensor();
  std::size_t n = 0;
  for (std::size_t k = 0; k < d->size(); ++k)
    for (const auto& b : d->frame(k).bearings) {
      const Landmark* l = d->landmarks()->find(b.landmark_id);
      ASSERT_NE(l, nullptr);
      EXPECT_LT(std::fabs(wrapPi(bs.bearing(*d->frame(k).ground_truth, l->position.head<2>()) -
                                 b.bearing_rad)),
                6 * o.sim_bearing_noise_rad + 1e-9);
      EXPECT_LE(std::fabs(b.bearing_rad), bs.fov_half_rad + 6 * o.sim_bearing_noise_rad);
      ++n;
    }
  EXPECT_GT(n, 50u);
}

TEST(Simulator, RenderingAgreesWithTheCameraModel) {
  SimulatorOptions o = small();
  o.sim_floor = false;
  o.sim_width = 320;
  o.sim_height = 240;
  o.sim_camera_pitch_rad = 0.1;
  const SimWorld w = makeWorld(o);
  const PinholeCamera cam = simulatorCamera(o);
  const CameraMount m = simulatorMount(o);
  const SimRenderer r(w, cam, m);
  // Facing the room's +y wall (y = 3.5) from (0.3, -2): the loop's pillar is not in the way at
  // x = 0.3 + ... (the pillar spans |x| <= 0.7, so look from x = 2).
  const Pose2 pose(2.0, -1.0, 0.0);
  const cv::Mat img = r.render(pose);
  // Column through the image centre: project the wall's foot and top.
  Eigen::Vector2d foot, top;
  const double wx = 2.0 - m.forward_m * 0;  // straight ahead of the camera
  ASSERT_TRUE(projectWorldPoint(cam, m, pose, {wx, 3.5, 0.0}, &foot));
  ASSERT_TRUE(projectWorldPoint(cam, m, pose, {wx, 3.5, o.sim_wall_height_m}, &top));
  const int u = static_cast<int>(std::lround(foot.x()));
  ASSERT_GT(foot.y(), top.y());
  for (int v = 0; v < img.rows; ++v) {
    const int val = img.at<uint8_t>(v, u);
    if (v > foot.y() + 1.0) {
      EXPECT_EQ(val, w.plain_floor_grey) << "row " << v;
    }
    if (v < top.y() - 1.0) {
      EXPECT_EQ(val, w.ceiling_grey) << "row " << v;
    }
  }
  // Between them the wall's photograph: not constant.
  cv::Mat col = img.col(u).rowRange(static_cast<int>(top.y()) + 2, static_cast<int>(foot.y()) - 1);
  cv::Scalar mean, sd;
  cv::meanStdDev(col, mean, sd);
  EXPECT_GT(sd[0], 5.0);
}

TEST(Simulator, LandmarksAreTheSameTexturePointAcrossFrames) {
  SimulatorOptions o = small();
  o.sim_width = 320;
  o.sim_height = 240;
  o.sim_image_noise = 0;
  o.sim_landmarks = 150;
  const SimWorld w = makeWorld(o);
  const PinholeCamera cam = simulatorCamera(o);
  const CameraMount m = simulatorMount(o);
  const SimRenderer r(w, cam, m);
  const auto truth = makeTrajectory(o);
  const LandmarkMap map = makeLandmarks(o, w);
  ASSERT_EQ(map.size(), 150u);
  const cv::Mat a = r.render(truth[0]), b = r.render(truth[2]);
  int tested = 0, similar = 0;
  const int h = 5;
  for (const Landmark& l : map.landmarks) {
    Eigen::Vector2d ua, ub;
    if (!projectWorldPoint(cam, m, truth[0], l.position, &ua) ||
        !projectWorldPoint(cam, m, truth[2], l.position, &ub))
      continue;
    if (!cam.inImage(ua, h + 2) || !cam.inImage(ub, h + 2)) continue;
    const Eigen::Vector3d C = m.centre(truth[0]);
    const Eigen::Vector2d d = l.position.head<2>() - C.head<2>();
    if (r.wallDistance2d(C.head<2>(), d.normalized()) < d.norm() - 1e-3) continue;  // hidden
    auto patch = [&](const cv::Mat& img, const Eigen::Vector2d& p) {
      cv::Mat out;
      cv::getRectSubPix(img, cv::Size(2 * h + 1, 2 * h + 1), cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y())), out, CV_32F);
      return out;
    };
    cv::Mat res;
    cv::matchTemplate(patch(a, ua), patch(b, ub), res, cv::TM_CCOEFF_NORMED);
    ++tested;
    if (res.at<float>(0, 0) > 0.7f) ++similar;
  }
  ASSERT_GT(tested, 10);
  EXPECT_GT(similar, tested * 8 / 10) << similar << " of " << tested;
}

TEST(Simulator, OdometryBias) {
  SimulatorOptions o = small();
  o.sim_frames = 200;
  o.sim_odometry_noise = false;
  const auto truth = makeTrajectory(o);
  auto totalRot = [](const std::vector<Pose2>& v) {
    double s = 0;
    for (std::size_t k = 1; k < v.size(); ++k) s += wrapPi(v[k].beta - v[k - 1].beta);
    return s;
  };
  auto distance = [](const std::vector<Pose2>& v) {
    double s = 0;
    for (std::size_t k = 1; k < v.size(); ++k) s += std::fabs(decomposeFsr(v[k - 1], v[k]).forward_m);
    return s;
  };
  const double rt = totalRot(truth);
  ASSERT_GT(std::fabs(rt), 1.0);
  const auto exact = makeOdometry(o, truth);
  EXPECT_NEAR(totalRot(exact), rt, 1e-9);
  EXPECT_NEAR(exact.back().x, truth.back().x, 1e-9);
  o.sim_turn_scale = 0.9638;
  EXPECT_NEAR(totalRot(makeOdometry(o, truth)), 0.9638 * rt, 1e-9);
  o.sim_turn_scale = 1.0;
  o.sim_drift_rad_per_m = 0.02;
  EXPECT_NEAR(totalRot(makeOdometry(o, truth)) - rt, 0.02 * distance(truth), 1e-6);
  // With noise: the same seed, the same odometry; the spread grows with the alphas.
  o.sim_drift_rad_per_m = 0;
  o.sim_odometry_noise = true;
  const auto n1 = makeOdometry(o, truth), n2 = makeOdometry(o, truth);
  EXPECT_EQ(n1.back(), n2.back());
  EXPECT_GT(std::hypot(n1.back().x - truth.back().x, n1.back().y - truth.back().y), 1e-3);
}

TEST(Simulator, Textures) {
  SimulatorOptions o = small();
  if (fs::exists(std::string(kDefaultTextureDir) + "/graf1.png")) {
    const SimWorld w = makeWorld(o);
    EXPECT_NE(w.texture_source.find("photographs"), std::string::npos);
    EXPECT_GE(w.textures.size(), 4u);
  }
  o.texture_dir = test::tempDir("no-textures");
  const SimWorld p = makeWorld(o);
  EXPECT_EQ(p.texture_source, "procedural");
  EXPECT_EQ(p.textures.size(), 8u);
  // Procedural textures are rich in corners: landmarks still found.
  EXPECT_EQ(makeLandmarks(o, p).size(), static_cast<std::size_t>(o.sim_landmarks));
  o.allow_procedural_textures = false;
  EXPECT_THROW(makeWorld(o), Error);
}

TEST(Simulator, OtherTrajectoriesStayInsideTheirWorlds) {
  for (const char* t : {"loop", "figure8", "corridor"}) {
    SimulatorOptions o = small();
    o.sim_trajectory = t;
    o.sim_frames = 1500;
    const SimWorld w = makeWorld(o);
    const SimRenderer r(w, simulatorCamera(o), simulatorMount(o));
    for (const Pose2& p : makeTrajectory(o)) {
      // At least 0.25 m from every wall in every direction.
      for (int i = 0; i < 16; ++i) {
        const double a = i * kTwoPi / 16;
        ASSERT_GT(r.wallDistance2d({p.x, p.y}, {std::cos(a), std::sin(a)}), 0.25) << t;
      }
    }
  }
}

TEST(Simulator, RejectsBadOptions) {
  SimulatorOptions o = small();
  o.sim_camera_height_m = 3.0;
  EXPECT_THROW(makeWorld(o), Error);
  o = small();
  o.sim_frames = 1;
  EXPECT_THROW(simulateLog(o, test::tempDir("bad")), Error);
}

TEST(Simulator, DemoCacheIsGeneratedOnceAndKeyedByParameters) {
  const std::string root = test::tempDir("demo-cache");
  ParamSet p;
  p.setOrThrow("sim_frames", 4.0);
  p.setOrThrow("sim_width", 64.0);
  p.setOrThrow("sim_height", 48.0);
  int calls = 0;
  const std::string a = ensureDemoLog(p, [&](std::size_t, std::size_t) { ++calls; return true; }, root);
  EXPECT_EQ(calls, 4);
  EXPECT_TRUE(fs::exists(a + "/manifest.txt"));
  const std::string b = ensureDemoLog(p, [&](std::size_t, std::size_t) { ++calls; return true; }, root);
  EXPECT_EQ(a, b);
  EXPECT_EQ(calls, 4);  // not generated again
  EXPECT_EQ(openDataset(a)->size(), 4u);
  p.setOrThrow("seed", 7.0);
  const std::string c = ensureDemoLog(p, {}, root);
  EXPECT_NE(a, c);
  // Cancelled: an Error, and nothing left in the cache.
  p.setOrThrow("seed", 8.0);
  EXPECT_THROW(ensureDemoLog(p, [](std::size_t d, std::size_t) { return d < 2; }, root), Error);
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(root)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 2u);
}

TEST(Simulator, CliSimulate) {
  const std::string dir = test::tempDir("cli-sim") + "/log";
  const auto r = test::runCommand(test::cliPath() + " simulate --out " + dir +
                                  " --seed 3 --set sim_frames=3 --set sim_width=64 --set sim_height=48");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find(dir), std::string::npos);
  EXPECT_EQ(openDataset(dir)->size(), 3u);
  const auto bad = test::runCommand(test::cliPath() + " simulate --out " + dir + " --set sim_frames=0");
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.err.find("sim_frames"), std::string::npos) << bad.err;
  const auto noOut = test::runCommand(test::cliPath() + " simulate --seed 3");
  EXPECT_EQ(noOut.exitCode, 2);
}

TEST(Simulator, ColumnShortcutRendersLikeTheGeneralRayCaster) {
  // pitch = 0 takes the per-column shortcut; a pitch of 1e-9 rad the general per-pixel path.
  SimulatorOptions o = small();
  o.sim_width = 320;
  o.sim_height = 240;
  const SimWorld w = makeWorld(o);
  const PinholeCamera cam = simulatorCamera(o);
  CameraMount level = simulatorMount(o), tilted = level;
  tilted.pitch_rad = 1e-9;
  const SimRenderer a(w, cam, level), b(w, cam, tilted);
  for (const Pose2& p : makeTrajectory(o)) {
    cv::Mat d;
    cv::absdiff(a.render(p), b.render(p), d);
    EXPECT_LT(cv::mean(d)[0], 0.5);
    EXPECT_GT(cv::countNonZero(d <= 2), d.total() * 99 / 100);
  }
}
