// MCL on MRCLAM Dataset 6, bearing-only (the range is never used): the acceptance numbers of
// docs/localization.md, with the parameters of eval/mcl_mrclam.json. Each test runs all five
// robots (3000 particles; global localization starts with 10^5 and KLD-sampling shrinks them).
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/dataset.h"
#include "monoscope/localization.h"
#include "test_support.h"

using namespace monoscope;

namespace {

const char* kData = "mrclam/MRCLAM_Dataset6";

const Dataset& robot(int r) {
  static std::unique_ptr<Dataset> logs[6];
  if (!logs[r]) logs[r] = readMrclam(test::sharedDataDir() + "/" + kData, r);
  return *logs[r];
}

ParamSet tuned() {
  ParamSet p;
  p.load(test::sourceDir() + "/eval/mcl_mrclam.json");
  return p;
}

MclRunSummary run(int r, const ParamSet& p, bool global) {
  MclLocalizer loc(robot(r), p, global);
  return runLocalization(loc);
}

// Tracking runs are shared by the tracking and the global test.
const MclRunSummary& tracking(int r) {
  static std::unique_ptr<MclRunSummary> s[6];
  if (!s[r]) s[r] = std::make_unique<MclRunSummary>(run(r, tuned(), false));
  return *s[r];
}

}  // namespace

TEST(MclMrclam, TrackingKnownIds) {
  MONOSCOPE_REQUIRE_SHARED_DATA(kData);
  double sum = 0, worst = 0;
  for (int r = 1; r <= 5; ++r) {
    const MclRunSummary& s = tracking(r);
    std::printf("robot %d: tracking RMSE %.4f m over %zu frames\n", r, s.rmse_m, s.t.size());
    sum += s.rmse_m;
    worst = std::max(worst, s.rmse_m);
    EXPECT_EQ(s.associations, s.associations_correct);
  }
  std::printf("tracking: mean %.4f m, worst %.4f m\n", sum / 5, worst);
  // Acceptance: mean <= 0.16 m, none above 0.25 m (seed 42: 0.158 / 0.210; seeds 1-3:
  // 0.153-0.157 mean; docs/localization.md).
  EXPECT_LE(sum / 5, 0.16);
  EXPECT_LE(worst, 0.25);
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

TEST(MclMrclam, GlobalLocalizationLocksOnWithin60s) {
  MONOSCOPE_REQUIRE_SHARED_DATA(kData);
  ParamSet p = tuned();
  p.setOrThrow("mcl_particles", 100000);
  p.setOrThrow("mcl_kld", "true");
  p.setOrThrow("mcl_kld_min_particles", 3000);
  for (int r = 1; r <= 5; ++r) {
    const MclRunSummary g = run(r, p, true);
    const long k = lockOnFrame(g, 0.3, 10.0);
    ASSERT_GE(k, 0) << "robot " << r << " never locks on";
    const double tLock = g.t[static_cast<std::size_t>(k)] - g.t[0];
    const double after = rmseFrom(g, static_cast<std::size_t>(k));
    const double trackAfter = rmseFrom(tracking(r), static_cast<std::size_t>(k));
    std::printf("robot %d: lock-on after %.1f s; RMSE after lock %.4f m, tracking %.4f m (%+.1f%%)\n",
                r, tLock, after, trackAfter, 100.0 * (after / trackAfter - 1.0));
    EXPECT_LE(tLock, 60.0) << "robot " << r;
    EXPECT_LE(after, 1.15 * trackAfter) << "robot " << r;
  }
}
