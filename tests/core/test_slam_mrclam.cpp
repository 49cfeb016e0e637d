// FastSLAM on MRCLAM Dataset 6, bearing-only, known ids, no map given (eval/slam_mrclam.json:
// FastSLAM 2.0, 2000 particles in 4 islands, per-particle candidates, bounded conversion, the
// smoothed estimate with the islands alike): the goals over the first five seeds of the
// sweep in docs/sweeps.md, for the best particle and the smoothed estimate, and per robot
// against dead reckoning; and bit-for-bit determinism on real data.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/evaluation.h"
#include "monoscope/parallel.h"
#include "monoscope/params.h"
#include "monoscope/slam.h"
#include "monoscope/slam_evaluation.h"
#include "test_support.h"

using namespace monoscope;

namespace {
const char* kData = "mrclam/MRCLAM_Dataset6";

ParamSet tuned() {
  ParamSet p;
  p.load(test::sourceDir() + "/eval/slam_mrclam.json");
  return p;
}

std::unique_ptr<Dataset> robot(int r, const ParamSet& p) {
  return openDataset(test::sharedDataDir() + "/" + kData + "#robot" + std::to_string(r),
                     DatasetOptions::fromParams(p));
}

// One robot's run at one seed: the figures the goals are read on.
struct RobotRun {
  double ate = 0, ate_dr = 0, ate_s = 0;
  std::size_t mapped = 0, mapped_s = 0, path = 0, path_s = 0;
  bool smoothed = false;
  std::vector<double> lm, lm_s;  // landmark errors, best particle and smoothed
};

RobotRun runRobot(int r, std::uint64_t seed) {
  ParamSet p = tuned();
  p.setOrThrow("seed", static_cast<double>(seed));
  auto d = robot(r, p);
  SlamRunner run(*d, p);
  const SlamRunSummary s = runSlam(run);
  RobotRun o;
  const auto eb = evaluateTrajectory(d->groundTruthTrack(), s.best_path);
  o.ate = eb.ate_aligned_m.rmse;
  o.ate_dr = evaluateTrajectory(d->groundTruthTrack(), d->odometryTrack()).ate_aligned_m.rmse;
  o.lm = landmarkErrors(s.map, *d->landmarks(), eb.align_rotation_rad, eb.align_translation_m);
  o.mapped = s.map.size();
  o.path = s.best_path.size();
  o.smoothed = s.smoothed != nullptr;
  if (s.smoothed) {
    const auto es = evaluateTrajectory(d->groundTruthTrack(), s.smoothed->path);
    o.ate_s = es.ate_aligned_m.rmse;
    o.lm_s = landmarkErrors(s.smoothed->map, *d->landmarks(), es.align_rotation_rad,
                            es.align_translation_m);
    o.mapped_s = s.smoothed->map.size();
    o.path_s = s.smoothed->path.size();
  }
  return o;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
}  // namespace

// The three goals (docs/slam.md) over the five robots at one seed: mean ATE <= 0.30 m,
// worst robot <= 0.45 m, median error of the pooled landmarks <= 0.30 m; read for the best
// particle and for the smoothed estimate. The first five seeds of the 20-seed sweep
// (docs/sweeps.md, "MRCLAM SLAM"): 25 runs of about 35 CPU s, two at a time, about 15 CPU
// minutes, the suite's largest test (the budget: five seeds fit CI's 40 minutes, the 20 of the
// sweep would not). Over the 20 seeds the best particle meets the two ATE goals at 12, the
// smoothed estimate at 19. At these five (measured 985 CPU s): the best particle meets all
// three at 3 (42, 2, 3); the smoothed estimate meets the two ATE goals at 4 (not seed 1) but
// all three at 2 (42, 4), its pooled landmark median 0.288-0.433 m. Asserted as measured, k of
// 5 with the goals' thresholds; the name says so. The per-robot checks hold at every seed.
TEST(SlamMrclam, Dataset6BestParticleMeetsGoalsAtThreeOfFiveSeedsSmoothedAteAtFourAllAtTwo) {
  MONOSCOPE_REQUIRE_SHARED_DATA(kData);
  const std::vector<std::uint64_t> seeds = {42, 1, 2, 3, 4};
  std::vector<RobotRun> runs(seeds.size() * 5);
  parallelFor(runs.size(), 2, [&](std::size_t i) {
    runs[i] = runRobot(static_cast<int>(i % 5) + 1, seeds[i / 5]);
  });
  int best_ok = 0, smooth_ok = 0, smooth_ate_ok = 0;
  for (std::size_t k = 0; k < seeds.size(); ++k) {
    double sum = 0, worst = 0, sumS = 0, worstS = 0;
    std::size_t mapped = 0;
    std::vector<double> lm, lmS;
    for (int r = 1; r <= 5; ++r) {
      const RobotRun& o = runs[k * 5 + (r - 1)];
      std::printf("seed %llu robot %d: ATE %.3f m (dead reckoning %.3f m), %zu landmarks, median "
                  "landmark error %.3f m; smoothed ATE %.3f m, %zu landmarks\n",
                  static_cast<unsigned long long>(seeds[k]), r, o.ate, o.ate_dr, o.mapped,
                  median(o.lm), o.ate_s, o.mapped_s);
      // Per robot, at every seed: better than half the dead reckoning, every landmark but
      // the ones whose histogram stays open (slam_init_bounded) mapped, the smoothed
      // estimate present, as long as the path and holding any island's landmarks.
      EXPECT_LT(o.ate, 0.5 * o.ate_dr) << "seed " << seeds[k] << " robot " << r;
      EXPECT_GE(o.mapped, 13u) << "seed " << seeds[k] << " robot " << r;
      EXPECT_TRUE(o.smoothed) << "seed " << seeds[k] << " robot " << r;
      EXPECT_EQ(o.path_s, o.path) << "seed " << seeds[k] << " robot " << r;
      EXPECT_GE(o.mapped_s, o.mapped) << "seed " << seeds[k] << " robot " << r;
      sum += o.ate;
      worst = std::max(worst, o.ate);
      sumS += o.ate_s;
      worstS = std::max(worstS, o.ate_s);
      mapped += o.mapped;
      lm.insert(lm.end(), o.lm.begin(), o.lm.end());
      lmS.insert(lmS.end(), o.lm_s.begin(), o.lm_s.end());
    }
    const bool b = sum / 5 <= 0.30 && worst <= 0.45 && median(lm) <= 0.30;
    const bool sa = sumS / 5 <= 0.30 && worstS <= 0.45;
    const bool s = sa && median(lmS) <= 0.30;
    std::printf("seed %llu: best particle mean ATE %.3f m, worst %.3f m, landmark median %.3f m "
                "(%zu landmarks): %s; smoothed %.3f / %.3f / %.3f m: %s\n",
                static_cast<unsigned long long>(seeds[k]), sum / 5, worst, median(lm), mapped,
                b ? "all three goals" : "misses", sumS / 5, worstS, median(lmS),
                s ? "all three goals" : "misses");
    EXPECT_GE(mapped, 70u) << "seed " << seeds[k];
    best_ok += b;
    smooth_ok += s;
    smooth_ate_ok += sa;
  }
  std::printf("all three goals: best particle at %d of 5 seeds, smoothed at %d of 5 (its two ATE "
              "goals at %d of 5)\n", best_ok, smooth_ok, smooth_ate_ok);
  EXPECT_EQ(best_ok, 3);
  EXPECT_EQ(smooth_ate_ok, 4);
  EXPECT_EQ(smooth_ok, 2);
}

TEST(SlamMrclam, SameSeedSameBits) {
  MONOSCOPE_REQUIRE_SHARED_DATA(kData);
  ParamSet p = tuned();
  p.setOrThrow("slam_particles", 100.0);
  auto d = robot(2, p);
  SlamRunner a(*d, p), b(*d, p);
  const auto sa = runSlam(a), sb = runSlam(b);
  ASSERT_EQ(sa.best_path.size(), sb.best_path.size());
  for (std::size_t k = 0; k < sa.best_path.size(); ++k)
    ASSERT_EQ(sa.best_path[k].pose, sb.best_path[k].pose) << k;
  for (std::size_t k = 0; k < sa.mean_track.size(); ++k)
    ASSERT_EQ(sa.mean_track[k].pose, sb.mean_track[k].pose) << k;
  ASSERT_TRUE(sa.smoothed && sb.smoothed);
  ASSERT_EQ(sa.smoothed->path.size(), sb.smoothed->path.size());
  for (std::size_t k = 0; k < sa.smoothed->path.size(); ++k)
    ASSERT_EQ(sa.smoothed->path[k].pose, sb.smoothed->path[k].pose) << k;
  ASSERT_EQ(sa.smoothed->map.size(), sb.smoothed->map.size());
  for (std::size_t i = 0; i < sa.smoothed->map.size(); ++i)
    EXPECT_EQ(sa.smoothed->map[i].mean, sb.smoothed->map[i].mean) << i;
}
