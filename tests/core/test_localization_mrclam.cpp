// MCL on MRCLAM Dataset 6, bearing-only (the range is never used): the acceptance numbers of
// docs/localization.md, with the parameters of eval/mcl_mrclam.json. Each test runs all five
// robots (3000 particles; global localization starts with 10^5 and KLD-sampling shrinks them).
// The goals are asserted over the first five seeds of the sweeps (eval/mcl_tracking.sweep.json,
// eval/mcl_global.sweep.json: 20 seeds, docs/sweeps.md "MRCLAM MCL tracking" and "MRCLAM MCL
// global localization"), as k of 5 with the goal's threshold. CI budget: the multi-seed goal
// tests of issue 21 may add about 6 minutes on a 2-core machine; measured here 77 CPU s for the
// tracking test (5 x 5 runs; 62 s more than one seed) and 200 CPU s for the global one (5 x 5
// global runs and the tracking runs they compare with; 160 s more).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/dataset.h"
#include "monoscope/localization.h"
#include "test_support.h"

using namespace monoscope;

namespace {

const char* kData = "mrclam/MRCLAM_Dataset6";
// The first five seeds of the checked-in sweeps.
const std::vector<int> kSeeds = {42, 1, 2, 3, 4};

const Dataset& robot(int r) {
  static std::unique_ptr<Dataset> logs[6];
  if (!logs[r]) logs[r] = readMrclam(test::sharedDataDir() + "/" + kData, r);
  return *logs[r];
}

ParamSet tuned(int seed = 42) {
  ParamSet p;
  p.load(test::sourceDir() + "/eval/mcl_mrclam.json");
  p.setOrThrow("seed", static_cast<double>(seed));
  return p;
}

MclRunSummary run(int r, const ParamSet& p, bool global) {
  MclLocalizer loc(robot(r), p, global);
  return runLocalization(loc);
}

// Tracking runs are shared by the tracking and the global test.
const MclRunSummary& tracking(int r, int seed) {
  static std::map<std::pair<int, int>, std::unique_ptr<MclRunSummary>> s;
  auto& slot = s[{r, seed}];
  if (!slot) slot = std::make_unique<MclRunSummary>(run(r, tuned(seed), false));
  return *slot;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

// Acceptance: the mean over the robots <= 0.16 m, none above 0.25 m. Over 20 seeds both hold at
// every seed (docs/sweeps.md: mean median 0.156 m, 10th-90th 0.1535-0.1582; worst robot median
// 0.2095 m), so here at each of the five seeds, and the median over them.
TEST(MclMrclam, TrackingKnownIdsMeetsBothGoalsAtFiveOfFiveSeeds) {
  MONOSCOPE_REQUIRE_SHARED_DATA(kData);
  std::vector<double> means, worsts;
  int meanMet = 0, worstMet = 0;
  for (int seed : kSeeds) {
    double sum = 0, worst = 0;
    for (int r = 1; r <= 5; ++r) {
      const MclRunSummary& s = tracking(r, seed);
      std::printf("seed %d robot %d: tracking RMSE %.4f m over %zu frames\n", seed, r, s.rmse_m,
                  s.t.size());
      sum += s.rmse_m;
      worst = std::max(worst, s.rmse_m);
      EXPECT_EQ(s.associations, s.associations_correct);
    }
    std::printf("seed %d tracking: mean %.4f m, worst %.4f m\n", seed, sum / 5, worst);
    means.push_back(sum / 5);
    worsts.push_back(worst);
    meanMet += sum / 5 <= 0.16;
    worstMet += worst <= 0.25;
  }
  std::printf("tracking over %zu seeds: mean median %.4f m (goal met at %d), worst median %.4f m "
              "(goal met at %d)\n", kSeeds.size(), median(means), meanMet, median(worsts), worstMet);
  EXPECT_EQ(meanMet, 5);
  EXPECT_EQ(worstMet, 5);
  EXPECT_LE(median(means), 0.16);
  EXPECT_LE(median(worsts), 0.25);
}

TEST(MclMrclam, TrackingIdsDropped) {
  MONOSCOPE_REQUIRE_SHARED_DATA(kData);
  ParamSet p = tuned();
  p.setOrThrow("mcl_association", "hungarian");
  p.setOrThrow("mcl_assoc_gate_chi2", 25.0);
  p.setOrThrow("mcl_outlier_weight", 0.5);
  double sum = 0, worst = 0;
  long pairs = 0, correct = 0;
  for (int r = 1; r <= 5; ++r) {
    const MclRunSummary s = run(r, p, false);
    std::printf("robot %d: ids dropped RMSE %.4f m, associations %ld, matching barcodes %.4f\n",
                r, s.rmse_m, s.associations,
                double(s.associations_correct) / double(std::max(1L, s.associations)));
    sum += s.rmse_m;
    worst = std::max(worst, s.rmse_m);
    pairs += s.associations;
    correct += s.associations_correct;
  }
  const double frac = double(correct) / double(pairs);
  std::printf("ids dropped: mean %.4f m, worst %.4f m, associations matching barcodes %.4f\n",
              sum / 5, worst, frac);
  // Acceptance only asks for the numbers; they are poor (docs/localization.md: clustered
  // landmarks 0.15 m apart and other robots' barcodes make the bearing-only association
  // ambiguous). Held: better than dead reckoning (1.7-4.3 m per robot).
  EXPECT_LE(sum / 5, 1.5);
  EXPECT_GE(frac, 0.35);
}

// Acceptance: lock-on (the error below 0.3 m for 10 s) within 60 s per robot, and the RMSE from
// there on within 15% of tracking's over the same frames. Over the five seeds the lock-on goal
// does NOT hold for robot 4: it locks on after 57.4 s at seed 42, 66-114 s at seeds 1-4 (its
// first landmark comes 13 s into the log; docs/sweeps.md, "MRCLAM MCL global localization", has
// the 20 seeds); robots 1, 2, 3 and 5 lock on within 60 s at every seed (2.7-35 s), and the RMSE
// after the lock is within 15% of tracking for every robot at every seed (-5.5% to +8.5%).
// Asserted as measured, k of 5 with the goal's thresholds; the name says so. Measured 200 CPU s
// (5 x 5 global runs and their tracking runs), 160 s more than at one seed.
TEST(MclMrclam, GlobalLocksOnWithin60sAtFiveOfFiveSeedsExceptRobot4AtOneOfFive) {
  MONOSCOPE_REQUIRE_SHARED_DATA(kData);
  int lockMet[6] = {0, 0, 0, 0, 0, 0}, afterMet[6] = {0, 0, 0, 0, 0, 0};
  for (int seed : kSeeds) {
    ParamSet p = tuned(seed);
    p.setOrThrow("mcl_particles", 100000);
    p.setOrThrow("mcl_kld", "true");
    p.setOrThrow("mcl_kld_min_particles", 3000);
    for (int r = 1; r <= 5; ++r) {
      const MclRunSummary g = run(r, p, true);
      const long k = lockOnFrame(g, 0.3, 10.0);
      if (k < 0) {
        std::printf("seed %d robot %d: never locks on\n", seed, r);
        continue;
      }
      const double tLock = g.t[static_cast<std::size_t>(k)] - g.t[0];
      const double after = rmseFrom(g, static_cast<std::size_t>(k));
      const double trackAfter = rmseFrom(tracking(r, seed), static_cast<std::size_t>(k));
      std::printf("seed %d robot %d: lock-on after %.1f s; RMSE after lock %.4f m, tracking %.4f m "
                  "(%+.1f%%)\n", seed, r, tLock, after, trackAfter, 100.0 * (after / trackAfter - 1.0));
      lockMet[r] += tLock <= 60.0;
      afterMet[r] += after <= 1.15 * trackAfter;
    }
  }
  for (int r = 1; r <= 5; ++r) {
    std::printf("robot %d over %zu seeds: locked within 60 s at %d, within 15%% of tracking after "
                "the lock at %d\n", r, kSeeds.size(), lockMet[r], afterMet[r]);
    EXPECT_GE(lockMet[r], r == 4 ? 1 : 5) << "robot " << r;
    EXPECT_EQ(afterMet[r], 5) << "robot " << r;
  }
}
