// Monte Carlo localization on simulator logs (issue 6's simulator items): kidnapping (the
// simulator's sim_kidnap_* path, odometry unchanged) on a bearing log with the ground-truth
// corner map, and a camera log localized in the simulator's SURF landmark map (U-SURF per
// frame, Hungarian association, pixel update): RMSE, pair precision, the frame result's camera
// fields and determinism. The numbers are in docs/localization.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/localization.h"
#include "monoscope/simulator.h"
#include "test_support.h"

using namespace monoscope;

namespace {

// A bearing log: bearings do not depend on the image size (the camera keeps its horizontal
// field of view), so tiny images keep the rendering cheap.
ParamSet kidnapLogParams() {
  ParamSet p;
  p.setOrThrow("sim_width", 64.0);
  p.setOrThrow("sim_height", 48.0);
  p.setOrThrow("sim_frames", 600.0);   // 120 s at 5 Hz
  p.setOrThrow("sim_kidnap_frame", 150.0);  // at 30 s: turned 90 degrees about the centre
  return p;
}

ParamSet kidnapMclParams(bool inject) {
  ParamSet p;
  p.setOrThrow("mcl_particles", 3000.0);
  p.setOrThrow("mcl_bearing_sigma", 0.01);
  p.setOrThrow("mcl_alpha_slow", inject ? 0.01 : 0.0);
  p.setOrThrow("mcl_alpha_fast", 0.2);
  p.setOrThrow("mcl_inject_mode", "observation");
  return p;
}

// The summary from frame `from` on.
MclRunSummary tail(const MclRunSummary& s, std::size_t from) {
  MclRunSummary t;
  t.t.assign(s.t.begin() + static_cast<std::ptrdiff_t>(from), s.t.end());
  t.error_m.assign(s.error_m.begin() + static_cast<std::ptrdiff_t>(from), s.error_m.end());
  return t;
}

// Seconds from the kidnap (frame kid) until the error is below 0.3 m for 10 s; -1 if never.
double recoveryTime(const MclRunSummary& s, std::size_t kid) {
  const MclRunSummary after = tail(s, kid);
  const long k = lockOnFrame(after, 0.3, 10.0);
  return k < 0 ? -1.0 : after.t[static_cast<std::size_t>(k)] - s.t[kid];
}

ParamSet cameraLogParams(int frames) {
  ParamSet p;
  p.setOrThrow("sim_frames", static_cast<double>(frames));
  p.setOrThrow("sim_bearings", "false");
  p.setOrThrow("sim_surf_map", "true");
  return p;
}

ParamSet cameraMclParams() {
  ParamSet p;
  p.setOrThrow("mcl_particles", 1000.0);
  p.setOrThrow("mcl_kld_min_particles", 500.0);
  return p;
}

}  // namespace

TEST(SimulatorKidnap, TruePathJumpsOdometryDoesNot) {
  SimulatorOptions o = SimulatorOptions::fromParams(kidnapLogParams());
  const std::vector<Pose2> planned = makeTrajectory(o);
  const std::vector<Pose2> truth = kidnapTrajectory(o, planned);
  const std::size_t kid = 150;
  for (std::size_t k = 0; k < kid; ++k) ASSERT_EQ(truth[k], planned[k]) << k;
  for (std::size_t k = kid; k < truth.size(); ++k) {
    // Turned by 90 degrees about the origin: (x, y) -> (-y, x).
    ASSERT_NEAR(truth[k].x, -planned[k].y, 1e-12);
    ASSERT_NEAR(truth[k].y, planned[k].x, 1e-12);
    ASSERT_NEAR(wrapPi(truth[k].beta - planned[k].beta - 0.5 * kPi), 0.0, 1e-12);
  }
  const double jump = std::hypot(truth[kid].x - planned[kid].x, truth[kid].y - planned[kid].y);
  EXPECT_GT(jump, 1.5);
  // Same steps after the kidnap: the odometry (made from the planned path) has no jump.
  const FsrStep a = decomposeFsr(planned[kid], planned[kid + 1]);
  const FsrStep b = decomposeFsr(truth[kid], truth[kid + 1]);
  EXPECT_NEAR(a.forward_m, b.forward_m, 1e-9);
  EXPECT_NEAR(a.rot_rad, b.rot_rad, 1e-9);

  // A kidnapping into the pillar or out of the room is refused, naming the parameters.
  const SimWorld w = makeWorld(o);
  EXPECT_EQ(firstPoseOutsideFreeSpace(w, truth, 0.15), -1);
  EXPECT_EQ(firstPoseOutsideFreeSpace(w, {Pose2(0, 0, 0)}, 0.15), 0);       // inside the pillar
  EXPECT_EQ(firstPoseOutsideFreeSpace(w, {Pose2(6.0, 0, 0)}, 0.15), 0);     // outside the room
  EXPECT_EQ(firstPoseOutsideFreeSpace(w, {Pose2(4.9, 0, 0)}, 0.15), 0);     // too close to a wall
  o.sim_kidnap_dx_m = 8.0;
  o.sim_frames = 200;
  try {
    simulateLog(o, test::tempDir("kidnap-bad"));
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sim_kidnap_dx_m"), std::string::npos) << e.what();
  }
  o.sim_kidnap_frame = 200;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("sim_kidnap_frame"), std::string::npos) << why;
}

TEST(MclSimulator, RecoversFromKidnappingWithInjectionOnly) {
  const std::string dir = test::tempDir("mcl-kidnap");
  simulateLog(SimulatorOptions::fromParams(kidnapLogParams()), dir);
  const auto d = openDataset(dir);
  ASSERT_EQ(d->size(), 600u);
  const std::size_t kid = 150;
  MclLocalizer loc(*d, kidnapMclParams(true), false);
  const MclRunSummary s = runLocalization(loc);
  MclRunSummary before = s;
  before.error_m.resize(kid);
  EXPECT_LT(rmseFrom(before, 0), 0.05);  // tracked before the kidnap
  EXPECT_GT(s.error_m[kid], 1.5);  // lost just after it
  const double rec = recoveryTime(s, kid);
  ASSERT_GE(rec, 0.0);
  std::printf("simulator kidnapping (%.2f m jump): recovered %.1f s later, RMSE from then %.4f m\n",
              s.error_m[kid], rec, rmseFrom(s, kid + static_cast<std::size_t>(std::lround(rec * 5.0))));
  EXPECT_LE(rec, 60.0);
  // The control: without injection the filter stays lost for (much more than) the 60 s.
  MclLocalizer plain(*d, kidnapMclParams(false), false);
  const MclRunSummary s2 = runLocalization(plain);
  const double rec2 = recoveryTime(s2, kid);
  std::printf("without injection: recovery %.1f s (-1 = never)\n", rec2);
  EXPECT_TRUE(rec2 < 0.0 || rec2 > 60.0) << rec2;
}

TEST(MclSimulator, CameraLogInSurfMapRmseAndDeterminism) {
  const std::string dir = test::tempDir("mcl-camera");
  const SimulatedLog log = simulateLog(SimulatorOptions::fromParams(cameraLogParams(120)), dir);
  const auto d = openDataset(dir);
  ASSERT_TRUE(d->landmarks());
  const LandmarkMap& map = *d->landmarks();
  EXPECT_EQ(map.descriptor_type, "usurf64");
  ASSERT_GT(map.size(), 1000u);
  // Every landmark is a wall point (the mean of coplanar ray hits; only those merged across a
  // pillar's corner are off the plane, by less than the merge radius) with a 64-D descriptor
  // and a Laplacian sign.
  const SimWorld w = makeWorld(SimulatorOptions::fromParams(cameraLogParams(120)));
  std::size_t onWall = 0;
  for (const Landmark& l : map.landmarks) {
    double dmin = 1e9;
    for (const Wall& wall : w.walls) {
      const Eigen::Vector2d e = wall.b - wall.a;
      const double u = std::clamp((l.position.head<2>() - wall.a).dot(e) / e.squaredNorm(), 0.0, 1.0);
      dmin = std::min(dmin, (wall.a + u * e - l.position.head<2>()).norm());
    }
    ASSERT_LT(dmin, 0.015) << l.id;
    onWall += dmin < 1e-6;
    ASSERT_EQ(l.descriptor.size(), 64u);
    ASSERT_TRUE(l.sign == 1 || l.sign == -1) << l.id;
  }
  EXPECT_GT(static_cast<double>(onWall), 0.99 * static_cast<double>(map.size()));

  const ParamSet p = cameraMclParams();
  MclLocalizer loc(*d, p, false);
  ASSERT_TRUE(loc.cameraMode());
  // The first frame's camera fields, for the image and assignment views.
  const MclFrameResult r0 = loc.step();
  ASSERT_EQ(r0.keypoints.size(), 300u);
  EXPECT_EQ(r0.match_input.feature_px.size(), r0.keypoints.size());
  EXPECT_TRUE(r0.match_input.landmark_desc.empty());
  EXPECT_TRUE(r0.match_input.feature_desc.empty());
  EXPECT_EQ(r0.match.features, static_cast<int>(r0.keypoints.size()));
  EXPECT_EQ(r0.match_landmark_ids.size(), static_cast<std::size_t>(r0.match.landmarks));
  EXPECT_EQ(r0.match_input.predicted_px.size(), r0.match_landmark_ids.size());
  ASSERT_GT(r0.pairs.size(), 50u);
  for (const MclPair& q : r0.pairs) {
    const int row = r0.match.feature_to_landmark[static_cast<std::size_t>(q.observation)];
    ASSERT_GE(row, 0);
    EXPECT_EQ(r0.match_landmark_ids[static_cast<std::size_t>(row)], q.landmark_id);
  }

  MclLocalizer a(*d, p, false), b(*d, p, false);
  const MclRunSummary sa = runLocalization(a);
  const MclRunSummary sb = runLocalization(b);
  const double precision = double(sa.associations_correct) / double(std::max(1L, sa.associations));
  std::printf("simulator camera log (%zu frames, %zu landmarks): RMSE %.4f m, %.1f pairs/frame, "
              "precision (3 px) %.4f\n",
              log.frames, log.landmarks, sa.rmse_m,
              double(sa.associations) / double(sa.t.size()), precision);
  EXPECT_LE(sa.rmse_m, 0.10);
  EXPECT_GT(precision, 0.8);
  ASSERT_EQ(sa.estimate.size(), sb.estimate.size());
  for (std::size_t k = 0; k < sa.estimate.size(); ++k) ASSERT_EQ(sa.estimate[k], sb.estimate[k]) << k;
}

TEST(LandmarkMapFile, SignsRoundTripAndBadSignsAreRefused) {
  LandmarkMap m;
  m.descriptor_type = "usurf64";
  for (int i = 0; i < 3; ++i) {
    Landmark l;
    l.id = i;
    l.position = Eigen::Vector3d(i, 2.0 * i, 0.5);
    l.sign = i == 0 ? -1 : 1;
    l.descriptor = {0.5f, -0.25f, static_cast<float>(i)};
    m.landmarks.push_back(l);
  }
  const std::string dir = test::tempDir("lm-signs");
  m.write(dir + "/landmarks.txt");
  const LandmarkMap r = LandmarkMap::read(dir + "/landmarks.txt");
  ASSERT_EQ(r.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(r.landmarks[i].sign, m.landmarks[i].sign);
    EXPECT_EQ(r.landmarks[i].descriptor, m.landmarks[i].descriptor);
    EXPECT_EQ(r.landmarks[i].position, m.landmarks[i].position);
  }
  {
    std::FILE* f = std::fopen((dir + "/bad.txt").c_str(), "w");
    std::fputs("# signs\n0 1 2 3 1 0.5\n1 1 2 3 2 0.5\n", f);
    std::fclose(f);
  }
  try {
    LandmarkMap::read(dir + "/bad.txt");
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt:3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sign"), std::string::npos) << e.what();
  }
}
