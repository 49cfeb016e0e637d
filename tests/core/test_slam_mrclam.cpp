// FastSLAM on MRCLAM Dataset 6, bearing-only, known ids, no map given (eval/slam_mrclam.json:
// FastSLAM 2.0, 2000 particles in 4 islands, per-particle candidates, bounded conversion, the
// smoothed estimate with the islands alike): the numbers docs/slam.md reports for the best
// particle and the smoothed estimate, asserted against the goals and, per robot, against
// dead reckoning; and bit-for-bit determinism on real data.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/evaluation.h"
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
}  // namespace

TEST(SlamMrclam, Dataset6KnownIdsNoMap) {
  MONOSCOPE_REQUIRE_SHARED_DATA(kData);
  const ParamSet p = tuned();
  double sum = 0, worst = 0, sumS = 0, worstS = 0;
  std::size_t mapped = 0;
  std::vector<double> lmErr, lmErrS;
  for (int r = 1; r <= 5; ++r) {
    auto d = robot(r, p);
    SlamRunner run(*d, p);
    const SlamRunSummary s = runSlam(run);
    const auto eb = evaluateTrajectory(d->groundTruthTrack(), s.best_path);
    const auto eo = evaluateTrajectory(d->groundTruthTrack(), d->odometryTrack());
    auto e = landmarkErrors(s.map, *d->landmarks(), eb.align_rotation_rad, eb.align_translation_m);
    std::vector<double> es = e;
    std::sort(es.begin(), es.end());
    std::printf("robot %d: ATE aligned %.3f m (dead reckoning %.3f m), landmarks %zu, median "
                "landmark error %.3f m\n",
                r, eb.ate_aligned_m.rmse, eo.ate_aligned_m.rmse, e.size(), es[es.size() / 2]);
    // A landmark whose histogram stays open to the far end stays a candidate
    // (slam_init_bounded): robot 1 maps 13 of its 15 here.
    EXPECT_GE(s.map.size(), 13u) << "robot " << r;
    mapped += s.map.size();
    EXPECT_LT(eb.ate_aligned_m.rmse, 0.6) << "robot " << r;
    EXPECT_LT(eb.ate_aligned_m.rmse, 0.5 * eo.ate_aligned_m.rmse) << "robot " << r;
    sum += eb.ate_aligned_m.rmse;
    worst = std::max(worst, eb.ate_aligned_m.rmse);
    lmErr.insert(lmErr.end(), e.begin(), e.end());
    // The cloud's smoothed estimate (the four islands alike: slam_smooth_temper 0).
    ASSERT_TRUE(s.smoothed) << "robot " << r;
    ASSERT_EQ(s.smoothed->path.size(), s.best_path.size());
    EXPECT_GE(s.smoothed->map.size(), s.map.size()) << "robot " << r;  // any island's landmarks
    const auto esm = evaluateTrajectory(d->groundTruthTrack(), s.smoothed->path);
    const auto e2 = landmarkErrors(s.smoothed->map, *d->landmarks(), esm.align_rotation_rad,
                                   esm.align_translation_m);
    std::printf("         smoothed: ATE aligned %.3f m, landmarks %zu\n", esm.ate_aligned_m.rmse,
                e2.size());
    sumS += esm.ate_aligned_m.rmse;
    worstS = std::max(worstS, esm.ate_aligned_m.rmse);
    lmErrS.insert(lmErrS.end(), e2.begin(), e2.end());
  }
  std::sort(lmErr.begin(), lmErr.end());
  const double med = lmErr[lmErr.size() / 2];
  std::printf("mean ATE %.3f m, worst %.3f m, median landmark error (%zu landmarks) %.3f m\n",
              sum / 5, worst, lmErr.size(), med);
  // Measured (seed 42) 0.240 / 0.304 / 0.299 m with 72 of the 75 landmarks mapped (docs/slam.md;
  // one filter of 1000 particles: 0.257 / 0.357 / 0.328; the session-3 preset
  // eval/slam_mrclam_shared.json: 0.438 / 0.758 / 0.451). The bounds are the goals; over
  // 20 seeds all three hold at 7 (docs/slam.md, "Islands").
  EXPECT_GE(mapped, 70u);
  EXPECT_LT(sum / 5, 0.30);
  EXPECT_LT(worst, 0.45);
  EXPECT_LT(med, 0.30);
  // The smoothed estimate: measured (seed 42) 0.236 / 0.360 / 0.288 m, 74 landmarks. Over 20
  // seeds (a Python alignment of the CLI's outputs) the three goals hold on average (0.251 /
  // 0.382 / 0.284) and at 14 seeds, against 8 for the best particle (docs/slam.md, "Smoothed
  // estimate").
  std::sort(lmErrS.begin(), lmErrS.end());
  const double medS = lmErrS[lmErrS.size() / 2];
  std::printf("smoothed: mean ATE %.3f m, worst %.3f m, median landmark error (%zu landmarks) "
              "%.3f m\n", sumS / 5, worstS, lmErrS.size(), medS);
  EXPECT_LT(sumS / 5, 0.30);
  EXPECT_LT(worstS, 0.45);
  EXPECT_LT(medS, 0.30);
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
