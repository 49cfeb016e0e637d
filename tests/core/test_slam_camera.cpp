// FastSLAM on simulator camera logs (issue 7's camera items): U-SURF per frame, one Hungarian
// association of the features with the mapped landmarks and the candidates, pixel EKF updates,
// 3-D candidate rays with Davison's depth histograms. The loop (640x480) is driven once round
// and 2 m beyond, so the map built at the start is seen again: ATE against the path length,
// median landmark error against the scene point each feature's ray from the true pose hits,
// loop closure (landmarks of the first frames matched again at the end), determinism, the
// reference computations themselves, and the errors. Numbers in docs/slam.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/evaluation.h"
#include "monoscope/simulator.h"
#include "monoscope/slam.h"
#include "monoscope/slam_evaluation.h"
#include "monoscope/slam_refine.h"
#include "test_support.h"
#include "slam_test_support.h"

using namespace monoscope;
using monoscope::test::expectError;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

ParamSet cameraLog(int frames) {
  ParamSet p;
  p.setOrThrow("sim_frames", static_cast<double>(frames));
  p.setOrThrow("sim_bearings", "false");
  return p;
}

// eval/slam_camera.json.
ParamSet cameraSlam() {
  ParamSet p;
  p.setOrThrow("slam_particles", 100.0);
  p.setOrThrow("slam_pixel_sigma", 2.0);
  p.setOrThrow("slam_weight_pixel_sigma", 4.0);
  p.setOrThrow("slam_hyp_max_depth", 10.0);
  p.setOrThrow("slam_hyp_spacing", "inverse");
  p.setOrThrow("match_w_space", 0.2);
  return p;
}

// A 40-frame 320x240 camera log, and SLAM with 20 particles on it: the quick cases.
std::unique_ptr<Dataset> smallCameraLog(const std::string& tag) {
  const std::string dir = test::tempDir(tag);
  ParamSet lp = cameraLog(40);
  lp.setOrThrow("sim_width", 320.0);
  lp.setOrThrow("sim_height", 240.0);
  simulateLog(SimulatorOptions::fromParams(lp), dir);
  return openDataset(dir);
}
ParamSet smallCameraSlam() {
  ParamSet p = cameraSlam();
  p.setOrThrow("slam_particles", 20.0);
  return p;
}

}  // namespace

TEST(SlamCameraReference, TriangulationAndSceneCastRecoverThePoint) {
  const PinholeCamera cam = PinholeCamera::fromFov(640, 480, 1.0);
  CameraMount mount;
  mount.height_m = 0.5;
  const Eigen::Vector3d X(0.4, 3.0, 0.9);
  SlamFeatureTracks tracks;
  for (int k = 0; k < 6; ++k) {
    const Pose2 pose(-0.3 + 0.15 * k, 0.1 * k, 0.02 * k);
    Eigen::Vector2d uv;
    ASSERT_TRUE(projectWorldPoint(cam, mount, pose, X, &uv));
    SlamPair pr;
    pr.landmark_id = 7;
    pr.measured_px = uv;
    // An outlier observation: 30 px off; it must be dropped.
    if (k == 3) pr.measured_px.x() += 30.0;
    tracks.add(pose, {pr});
  }
  const auto tri = tracks.triangulate(cam, mount);
  ASSERT_EQ(tri.size(), 1u);
  EXPECT_EQ(tri[0].id, 7);
  EXPECT_EQ(tri[0].observations, 5);
  EXPECT_LT((tri[0].mean - X).norm(), 1e-6);
  // The scene: a wall plane y = 3; the hit of the outlier is off, the median is not.
  const auto cast = [](const Eigen::Vector3d& o, const Eigen::Vector3d& d, Eigen::Vector3d* hit) {
    if (!(d.y() > 0)) return false;
    *hit = o + (3.0 - o.y()) / d.y() * d;
    return true;
  };
  const auto ref = tracks.castToScene(cam, mount, cast);
  ASSERT_EQ(ref.size(), 1u);
  EXPECT_LT((ref[0].mean - X).norm(), 1e-6);
  // landmarkErrors3d applies the alignment and pairs by id.
  SlamLandmark est = ref[0];
  est.mean = Eigen::Vector3d(3.0, -0.4, 0.9);  // X turned by -90 degrees about z
  const auto e = landmarkErrors3d({est}, ref, 0.5 * kPi, Eigen::Vector2d::Zero());
  ASSERT_EQ(e.size(), 1u);
  EXPECT_LT(e[0], 1e-9);
}

// The goals of the camera loop (docs/slam.md; issue 7): the landmark median within 10 cm, by
// the filter and after slam_refine, and the ATE within 2% of the path, asserted over the first
// five seeds of eval/slam_camera_loop.sweep.json (the log and the filter take the seed; the
// 20-seed figures are docs/sweeps.md's "Camera loop"), as k of 5 with the goal's threshold. The
// filter's map does NOT meet 10 cm over seeds: at 2 of 5 (0.086, 0.103, 0.097, 0.140, 0.127 m
// at seeds 42, 1-4); after slam_refine it does at 5 of 5 (0.055-0.092 m), and the ATE at 5 of 5
// (0.11-0.21% of the path); the name says so. At seed 42 also the run itself: candidates with
// 3-D rays, the loop closes (the first landmarks are matched again at the end), the runner's
// slam_refine equals a separate solve, determinism. CI budget (issue 21: about 6 minutes on a 2-core machine for the
// multi-seed goal tests): measured 69 CPU s for the five seeds (simulate and SLAM), about 55 s
// more than at one seed.
TEST(SlamCamera, LoopAteAndRefinedMapMeetGoalsAtFiveOfFiveSeedsFilterMapAtTwoOfFive) {
  int ateMet = 0, mapMet = 0, refinedMet = 0;
  std::vector<double> atePct, maps, refinedMaps;
  for (int seed : {42, 1, 2, 3, 4}) {
    const std::string dir = test::tempDir("slam-camera-" + std::to_string(seed));
    ParamSet lp = cameraLog(330);  // the ellipse is 17.5 m: once round and 2.3 m more
    lp.setOrThrow("seed", static_cast<double>(seed));
    simulateLog(SimulatorOptions::fromParams(lp), dir);
    const auto d = openDataset(dir);
    const auto so = readSimulatorOptions(dir);
    ASSERT_TRUE(so);
    EXPECT_EQ(so->sim_frames, 330);
    EXPECT_EQ(so->sim_trajectory, "loop");
    const SimWorld world = makeWorld(*so);

    ParamSet p = cameraSlam();
    p.setOrThrow("seed", static_cast<double>(seed));
    SlamRunner r(*d, p);
    ASSERT_TRUE(r.cameraMode());
    SlamFeatureTracks tracks;
    std::size_t frame = 0, maxEarly = 0;
    int earlyIdsEnd = -1;     // landmark/candidate ids made in the first 20 frames are < this
    std::size_t earlyMatchedAtEnd = 0;
    std::size_t candidateRows = 0, rays = 0;
    std::vector<SlamObservation> pixels;
    const SlamRunSummary sum = runSlam(r, slam_test::eachFrame([&](const SlamFrameResult& f) {
      ASSERT_TRUE(f.ground_truth);
      tracks.add(*f.ground_truth, f.pairs);
      appendSlamObservations(f, &pixels);
      if (frame == 0) {
        ASSERT_EQ(f.keypoints.size(), 300u);
        EXPECT_EQ(f.landmark_count, 0u);
        EXPECT_EQ(f.candidate_count, 20u);  // slam_camera_new_max
      }
      if (frame == 19)
        for (const auto& c : f.candidates) earlyIdsEnd = std::max(earlyIdsEnd, c.id + 1);
      for (const auto& c : f.candidates) {
        rays += c.ray3d;
        ASSERT_EQ(c.depth_m.size(), 100u);
      }
      for (std::uint8_t c : f.match.row_is_candidate) candidateRows += c;
      if (frame >= 310)
        for (const SlamPair& q : f.pairs)
          if (q.kind == SlamPair::Landmark && q.landmark_id < earlyIdsEnd) ++earlyMatchedAtEnd;
      maxEarly = std::max(maxEarly, f.map.size());
      ++frame;
    }));
    const EvaluationResult ev = evaluateTrajectory(d->groundTruthTrack(), sum.best_path, EvaluationOptions());
    const double len = ev.gt_length_m;
    const auto ref = tracks.castToScene(*d->camera(), d->mount(),
                                        [&](const Eigen::Vector3d& o, const Eigen::Vector3d& dd,
                                            Eigen::Vector3d* hit) {
                                          return castRayToScene(world, o, dd, hit);
                                        });
    const auto e = landmarkErrors3d(sum.map, ref, ev.align_rotation_rad, ev.align_translation_m);
    ASSERT_TRUE(sum.refined);
    const EvaluationResult er0 = evaluateTrajectory(d->groundTruthTrack(), sum.refined->path, EvaluationOptions());
    const auto eRef = landmarkErrors3d(sum.refined->map, ref, er0.align_rotation_rad, er0.align_translation_m);
    std::printf("seed %d camera SLAM loop: path %.2f m, ATE %.4f m (%.2f%%), %zu landmarks, %zu with "
                "a reference, median error %.4f m (refined %.4f m), early landmarks matched in the "
                "last 20 frames %zu\n",
                seed, len, ev.ate_aligned_m.rmse, 100.0 * ev.ate_aligned_m.rmse / len, sum.map.size(),
                e.size(), median(e), median(eRef), earlyMatchedAtEnd);
    EXPECT_GT(len, 19.0);
    atePct.push_back(100.0 * ev.ate_aligned_m.rmse / len);
    maps.push_back(median(e));
    refinedMaps.push_back(median(eRef));
    ateMet += ev.ate_aligned_m.rmse <= 0.02 * len;
    mapMet += median(e) <= 0.10;
    refinedMet += median(eRef) <= 0.10;
    if (seed != 42) continue;

    EXPECT_GT(rays, 0u);
    EXPECT_GT(candidateRows, 0u);
    EXPECT_GT(sum.map.size(), 500u);
    EXPECT_GT(e.size(), 0.9 * static_cast<double>(sum.map.size()));
    EXPECT_GT(earlyMatchedAtEnd, 20u) << "the loop did not close: the first landmarks are not seen again";

    // The bundle adjustment of the run (slam_refine): every pixel the filter associated and the
    // odometry, from the filter's estimate. It closes the loop on the whole path, not only on
    // the particles': the map's median error falls by a third (0.086 -> 0.055 m at seed 42).
    const SlamRefineSummary rf = refineSlamRun(*d, p, sum, pixels);
    const EvaluationResult er = evaluateTrajectory(d->groundTruthTrack(), rf.path, EvaluationOptions());
    const auto e2 = landmarkErrors3d(rf.map, ref, er.align_rotation_rad, er.align_translation_m);
    std::printf("refined: ATE %.4f m, median landmark error %.4f m, %zu pixel factors, %zu "
                "landmarks refined, cost %.1f -> %.1f in %d iterations (%s)\n",
                er.ate_aligned_m.rmse, median(e2), rf.observations, rf.landmarks_refined,
                rf.initial_cost, rf.final_cost, rf.iterations, rf.termination.c_str());
    EXPECT_EQ(rf.termination, "converged");
    // The runner ran the same solve at the last frame (slam_refine is on by default), from its
    // own log of the pixel factors.
    EXPECT_EQ(sum.refined->final_cost, rf.final_cost);
    EXPECT_EQ(sum.refined->observations, rf.observations);
    ASSERT_EQ(sum.refined->map.size(), rf.map.size());
    for (std::size_t j = 0; j < rf.map.size(); ++j) ASSERT_EQ(sum.refined->map[j].mean, rf.map[j].mean);
    // The refined map keeps the filter's landmarks, in order (landmark_errors.csv pairs them).
    ASSERT_EQ(rf.map.size(), sum.map.size());
    for (std::size_t j = 0; j < rf.map.size(); ++j) EXPECT_EQ(rf.map[j].id, sum.map[j].id) << j;
    EXPECT_GT(rf.landmarks_refined, 0.9 * static_cast<double>(sum.map.size()));
    EXPECT_LT(median(e2), 0.8 * median(e));
    EXPECT_LE(er.ate_aligned_m.rmse, ev.ate_aligned_m.rmse);

    // Same seed, same bits (the first 40 frames).
    SlamRunner a(*d, p), b(*d, p);
    for (int k = 0; k < 40; ++k) {
      const SlamFrameResult fa = a.stepNext(), fb = b.stepNext();
      ASSERT_EQ(fa.best_pose, fb.best_pose) << k;
      ASSERT_EQ(fa.estimate, fb.estimate) << k;
      ASSERT_EQ(fa.map.size(), fb.map.size()) << k;
    }
  }
  std::printf("camera loop over 5 seeds: ATE %% of the path median %.3f (<= 2%% at %d), landmark "
              "median %.4f m (<= 0.10 m at %d), refined %.4f m (<= 0.10 m at %d)\n",
              median(atePct), ateMet, median(maps), mapMet, median(refinedMaps), refinedMet);
  EXPECT_GE(ateMet, 5);
  EXPECT_GE(mapMet, 2);
  EXPECT_GE(refinedMet, 5);
}

TEST(SlamCamera, LogWithNeitherBearingsNorImagesIsRefused) {
  const std::string dir = test::tempDir("slam-camera-none");
  ParamSet lp = cameraLog(5);
  lp.setOrThrow("sim_width", 32.0);
  lp.setOrThrow("sim_height", 24.0);
  simulateLog(SimulatorOptions::fromParams(lp), dir);
  // The log has images: camera mode. Without them (the images list removed), an error.
  {
    const auto d = openDataset(dir);
    SlamRunner r(*d, ParamSet());
    EXPECT_TRUE(r.cameraMode());
  }
  std::remove((dir + "/images.txt").c_str());
  const auto d = openDataset(dir);
  expectError([&] { SlamRunner r(*d, ParamSet()); }, "bearing observations or a camera with images");
}

TEST(SlamCamera, SimulatorOptionsFileErrorsNameFileAndLine) {
  const std::string dir = test::tempDir("slam-camera-simtxt");
  EXPECT_FALSE(readSimulatorOptions(dir));
  {
    std::FILE* f = std::fopen((dir + "/simulator.txt").c_str(), "w");
    ASSERT_TRUE(f);
    std::fputs("# header\nsim_frames=12\nsim_width=-3\n", f);
    std::fclose(f);
  }
  expectError([&] { readSimulatorOptions(dir); }, "simulator.txt:3");
  expectError([&] { readSimulatorOptions(dir); }, "sim_width");
}

TEST(SlamCamera, FastSlam2ProposalTracksAndIsDeterministic) {
  const std::string dir = test::tempDir("slam-camera-fs2");
  simulateLog(SimulatorOptions::fromParams(cameraLog(120)), dir);
  const auto d = openDataset(dir);
  ParamSet p = cameraSlam();
  p.setOrThrow("slam_proposal", "fastslam2");
  p.setOrThrow("slam_particles", 30.0);
  SlamRunner a(*d, p), b(*d, p);
  const SlamRunSummary sa = runSlam(a), sb = runSlam(b);
  ASSERT_EQ(sa.best_path.size(), sb.best_path.size());
  for (std::size_t k = 0; k < sa.best_path.size(); ++k)
    ASSERT_EQ(sa.best_path[k].pose, sb.best_path[k].pose) << k;
  const EvaluationResult ev = evaluateTrajectory(d->groundTruthTrack(), sa.best_path, EvaluationOptions());
  // Dead reckoning on the same log, for scale.
  std::vector<TimedPose> odo;
  for (std::size_t k = 0; k < d->size(); ++k) odo.push_back({d->frame(k).t, d->frame(k).odometry});
  const EvaluationResult dr = evaluateTrajectory(d->groundTruthTrack(), odo, EvaluationOptions());
  std::printf("camera FastSLAM 2.0, 120 frames (7.1 m), 30 particles: ATE %.4f m, dead reckoning "
              "%.4f m, %zu landmarks\n",
              ev.ate_aligned_m.rmse, dr.ate_aligned_m.rmse, sa.map.size());
  EXPECT_LE(ev.ate_aligned_m.rmse, 0.02 * 7.1);
  EXPECT_GT(sa.map.size(), 200u);
}

// Poor odometry (alphas 0.2, CARMEN's turn scale 0.9638): the map must carry the scale the
// odometry gives instead of shrinking it (the depth prior of the candidates matters here: with
// slam_hyp_prior = spacing and inverse spacing the path came out 22% short and the ATE was
// worse than dead reckoning's, docs/slam.md).
TEST(SlamCamera, PoorOdometryLoopBeatsDeadReckoning) {
  const std::string dir = test::tempDir("slam-camera-poor");
  ParamSet lp = cameraLog(330);
  for (const char* a : {"alpha_for", "alpha_side", "alpha_rot"}) lp.setOrThrow(a, 0.2);
  lp.setOrThrow("alpha_rot_for", 0.05);
  lp.setOrThrow("sim_turn_scale", 0.9638);
  simulateLog(SimulatorOptions::fromParams(lp), dir);
  const auto d = openDataset(dir);
  ParamSet p = cameraSlam();
  for (const char* a : {"alpha_for", "alpha_side", "alpha_rot"}) p.setOrThrow(a, 0.2);
  p.setOrThrow("alpha_rot_for", 0.05);
  SlamRunner r(*d, p);
  const SlamRunSummary s = runSlam(r);
  std::vector<TimedPose> odo;
  for (std::size_t k = 0; k < d->size(); ++k) odo.push_back({d->frame(k).t, d->frame(k).odometry});
  const EvaluationResult ev = evaluateTrajectory(d->groundTruthTrack(), s.best_path, EvaluationOptions());
  const EvaluationResult dr = evaluateTrajectory(d->groundTruthTrack(), odo, EvaluationOptions());
  std::printf("camera SLAM, poor odometry: ATE %.4f m, dead reckoning %.4f m (aligned)\n",
              ev.ate_aligned_m.rmse, dr.ate_aligned_m.rmse);
  EXPECT_LT(ev.ate_aligned_m.rmse, 0.6 * dr.ate_aligned_m.rmse);
}

// The state is complete: restoring a snapshot and stepping again gives the same frames, bit for
// bit (candidates with their 3-D rays, the shared appearance table, the maps); a frame whose
// image has no features (a blank image) is a frame without observations, not an error.
TEST(SlamCamera, SnapshotRestoreRepeatsTheRunAndBlankFramesAreHarmless) {
  const auto d = smallCameraLog("slam-camera-snap");
  ParamSet p = smallCameraSlam();
  SlamRunner r(*d, p);
  for (int k = 0; k < 15; ++k) r.stepNext();
  const auto snap = r.snapshot();
  std::vector<SlamFrameResult> first;
  for (int k = 15; k < 30; ++k) first.push_back(r.stepNext());
  r.restore(*snap);
  for (int k = 15; k < 30; ++k) {
    const SlamFrameResult f = r.stepNext();
    const SlamFrameResult& g = first[static_cast<std::size_t>(k - 15)];
    ASSERT_EQ(f.best_pose, g.best_pose) << k;
    ASSERT_EQ(f.map.size(), g.map.size()) << k;
    ASSERT_EQ(f.candidate_count, g.candidate_count) << k;
    ASSERT_EQ(f.pairs.size(), g.pairs.size()) << k;
    for (std::size_t i = 0; i < f.map.size(); ++i) ASSERT_EQ(f.map[i].mean, g.map[i].mean) << k;
  }
  EXPECT_GT(first.back().landmark_count, 10u);
  // To the end: only the last frame carries the bundle adjustment (slam_refine), and a run
  // restored from the snapshot reaches the same one, bit for bit (the pixel log is state).
  auto toEnd = [&] {
    SlamFrameResult f;
    while (!r.done()) {
      f = r.stepNext();
      if (!r.done()) {
        EXPECT_FALSE(f.refined) << f.frame;
      }
    }
    return f;
  };
  const SlamFrameResult endA = toEnd();
  r.restore(*snap);
  const SlamFrameResult endB = toEnd();
  ASSERT_TRUE(endA.refined);
  ASSERT_TRUE(endB.refined);
  EXPECT_EQ(endA.refined->path.size(), d->size());
  EXPECT_GT(endA.refined->observations, 500u);
  EXPECT_LT(endA.refined->final_cost, endA.refined->initial_cost);
  EXPECT_EQ(endA.refined->final_cost, endB.refined->final_cost);
  for (std::size_t q = 0; q < d->size(); ++q)
    ASSERT_EQ(endA.refined->path[q].pose, endB.refined->path[q].pose) << q;
  p.setOrThrow("slam_refine", "false");
  SlamRunner off(*d, p);
  SlamFrameResult last;
  while (!off.done()) last = off.stepNext();
  EXPECT_FALSE(last.refined);
  EXPECT_EQ(last.best_pose, endA.best_pose);  // the filter itself is unchanged

  // A blank frame: no keypoints, no pairs, the filter goes on.
  SlamFilter flt(SlamOptions::fromParams(p), MotionOptions::fromParams(p), 42);
  flt.init(Pose2(0, 0, 0), 0.0);
  SlamFeatures none;
  none.descriptors = cv::Mat(0, 64, CV_32F);
  std::vector<int> conv;
  EXPECT_TRUE(flt.observeFeatures(none, *d->camera(), d->mount(), MatchOptions(), &conv, nullptr).empty());
  // Mismatched sizes are refused with a message that says what is wrong.
  SlamFeatures bad;
  bad.uv = {Eigen::Vector2d(10, 10)};
  bad.descriptors = cv::Mat(2, 64, CV_32F, cv::Scalar(0.1));
  expectError([&] { flt.observeFeatures(bad, *d->camera(), d->mount(), MatchOptions(), &conv, nullptr); },
              "descriptor rows");
}

// Map management (slam_landmark_min_match_ratio): a deleted landmark leaves the output map and
// is never associated again; the map is smaller than without deletion.
TEST(SlamCamera, UnreliableLandmarksAreDeleted) {
  const auto d = smallCameraLog("slam-camera-delete");
  ParamSet p = smallCameraSlam();
  SlamRunner keep(*d, p);
  const SlamRunSummary all = runSlam(keep);
  p.setOrThrow("slam_landmark_min_attempts", 3.0);
  p.setOrThrow("slam_landmark_min_match_ratio", 0.9);
  SlamRunner del(*d, p);
  std::vector<int> gone;  // ids that left the map
  std::vector<int> prev;
  bool reassociated = false;
  const SlamRunSummary some = runSlam(del, slam_test::eachFrame([&](const SlamFrameResult& f) {
    // (A landmark may be matched in the frame it is deleted in: it is judged after the frame's
    // association. From the next frame on it is gone.)
    for (const auto& q : f.pairs)
      if (std::find(gone.begin(), gone.end(), q.landmark_id) != gone.end()) reassociated = true;
    std::vector<int> now;
    for (const auto& l : f.map) now.push_back(l.id);
    for (int id : prev)
      if (std::find(now.begin(), now.end(), id) == now.end()) gone.push_back(id);
    prev = now;
  }));
  EXPECT_FALSE(gone.empty());
  EXPECT_FALSE(reassociated);
  EXPECT_LT(some.map.size(), all.map.size());
  EXPECT_GT(some.map.size(), 0u);
}
