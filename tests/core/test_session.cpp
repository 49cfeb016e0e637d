// Session: exact backward stepping through snapshots, bounded memory, parameter changes that
// re-run from the current frame or from the start, cancellation.
#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/rng.h"
#include "monoscope/session.h"

using namespace monoscope;

namespace {

// A small random-walk estimator: enough state (an RNG and a pose) for stepping back to be
// wrong if snapshots or parameter epochs were mishandled.
struct WalkResult : FrameResult {
  double sigma = 0;
};
struct WalkState : FilterState {
  Rng rng;
  Pose2 pose;
  double sigma = 0;
  std::size_t bytes() const override { return sizeof(*this); }
};
class WalkFilter : public SteppableFilter {
 public:
  explicit WalkFilter(std::size_t n) : n_(n) {}
  std::string name() const override { return "walk"; }
  std::size_t frameCount() const override { return n_; }
  double frameTime(std::size_t k) const override { return 100.0 + 0.5 * double(k); }
  void reset(const ParamSet& p) override {
    s_.rng.reseed(p.seed());
    s_.pose = Pose2();
    setParams(p);
  }
  void setParams(const ParamSet& p) override { s_.sigma = p.real("alpha_for"); }
  std::shared_ptr<const FrameResult> step(std::size_t k) override {
    s_.pose = s_.pose.compose(s_.rng.gaussian(s_.sigma), 1.0, s_.rng.gaussian(0.1));
    auto r = std::make_shared<WalkResult>();
    r->frame = k;
    r->time_s = frameTime(k);
    r->has_estimate = true;
    r->estimate = s_.pose;
    r->sigma = s_.sigma;
    return r;
  }
  std::shared_ptr<const FilterState> snapshot() const override {
    return std::make_shared<WalkState>(s_);
  }
  void restore(const FilterState& st) override { s_ = static_cast<const WalkState&>(st); }

 private:
  std::size_t n_;
  WalkState s_;
};

std::vector<Pose2> forwardRun(std::size_t n, const ParamSet& p) {
  Session s(std::make_unique<WalkFilter>(n), p);
  std::vector<Pose2> out;
  for (std::size_t k = 0; k < n; ++k) out.push_back(s.seek(k)->estimate);
  return out;
}

ParamSet params(double alpha, int seed = 42) {
  ParamSet p;
  p.setOrThrow("alpha_for", alpha);
  p.setOrThrow("seed", double(seed));
  return p;
}

}  // namespace

TEST(Session, SteppingBackIsExact) {
  const auto truth = forwardRun(300, params(0.2));
  Session s(std::make_unique<WalkFilter>(300), params(0.2));
  s.seek(299);
  Rng order(7);
  for (int i = 0; i < 200; ++i) {
    const std::size_t k = order.below(300);
    const auto r = s.seek(k);
    ASSERT_EQ(r->frame, k);
    ASSERT_EQ(r->estimate, truth[k]) << "frame " << k;
    ASSERT_EQ(s.current(), static_cast<long>(k));
  }
  // Step back one frame at a time from the end.
  s.seek(299);
  for (long k = 298; k >= 0; --k) ASSERT_EQ(s.prev()->estimate, truth[std::size_t(k)]);
  EXPECT_EQ(s.prev(), nullptr);
  for (std::size_t k = 1; k < 300; ++k) ASSERT_EQ(s.next()->estimate, truth[k]);
  EXPECT_EQ(s.next(), nullptr);
}

TEST(Session, BackwardSeekReRunsOnlyFromTheNearestSnapshot) {
  SessionOptions o;
  o.snapshot_every = 10;
  o.max_cached_results = 1;  // force real re-runs
  Session s(std::make_unique<WalkFilter>(200), params(0.2), o);
  s.seek(199);
  const auto before = s.stats().frames_stepped;
  s.seek(155);  // nearest snapshot: state before frame 150 -> 6 steps
  EXPECT_EQ(s.stats().frames_stepped - before, 6u);
}

// What the GUI's background prefetch relies on: the computed prefix grows with the frames
// computed, shrinks when a parameter change invalidates the future, and once the whole log is
// computed a seek anywhere re-runs at most snapshot_every frames.
TEST(Session, ComputedPrefixAndSeeksAfterAFullPass) {
  SessionOptions o;
  o.snapshot_every = 10;
  o.max_cached_results = 1;
  Session s(std::make_unique<WalkFilter>(200), params(0.2), o);
  EXPECT_EQ(s.computedPrefix(), 0u);
  s.seek(49);
  EXPECT_EQ(s.computedPrefix(), 50u);
  for (std::size_t k = 59; k < 200; k += 10) s.seek(k);  // the prefetch's chunks
  EXPECT_EQ(s.computedPrefix(), 200u);
  for (std::size_t k : {199u, 3u, 120u, 57u, 188u}) {
    const auto before = s.stats().frames_stepped;
    s.seek(k);
    EXPECT_LE(s.stats().frames_stepped - before, 10u) << k;
  }
  s.seek(80);
  s.setParams(params(0.3), Session::Rerun::FromCurrentFrame);
  EXPECT_EQ(s.computedPrefix(), 81u);
}

TEST(Session, MemoryStaysBoundedOnLongLogs) {
  SessionOptions o;
  o.snapshot_every = 5;
  o.max_snapshots = 16;
  o.max_cached_results = 50;
  const std::size_t n = 5000;
  Session s(std::make_unique<WalkFilter>(n), params(0.1), o);
  s.seek(n - 1);
  const auto st = s.stats();
  EXPECT_LE(st.snapshots, 16u);
  EXPECT_LE(st.cached_results, 50u);
  EXPECT_GE(st.snapshot_every, n / 16);
  // Still exact after thinning.
  const auto truth = forwardRun(n, params(0.1));
  for (std::size_t k : {0u, 1u, 777u, 2500u, 4998u}) EXPECT_EQ(s.seek(k)->estimate, truth[k]) << k;
}

TEST(Session, ParamChangeFromCurrentFrameKeepsThePast) {
  const auto oldRun = forwardRun(100, params(0.2));
  Session s(std::make_unique<WalkFilter>(100), params(0.2));
  s.seek(40);
  s.setParams(params(0.9), Session::Rerun::FromCurrentFrame);
  EXPECT_EQ(s.result()->estimate, oldRun[40]);
  const auto after = s.seek(99);
  EXPECT_NE(after->estimate, oldRun[99]);
  EXPECT_EQ(static_cast<const WalkResult&>(*after).sigma, 0.9);
  std::vector<Pose2> newRun;
  for (std::size_t k = 0; k < 100; ++k) newRun.push_back(s.seek(k)->estimate);
  for (std::size_t k = 0; k <= 40; ++k) ASSERT_EQ(newRun[k], oldRun[k]) << k;
  // Back before the change and forward again: the same new-parameter results, exactly.
  s.seek(10);
  for (std::size_t k : {41u, 60u, 99u, 45u}) EXPECT_EQ(s.seek(k)->estimate, newRun[k]) << k;
  EXPECT_EQ(static_cast<const WalkResult&>(*s.seek(20)).sigma, 0.2);
}

TEST(Session, ParamChangeFromStartEqualsAFreshRun) {
  const auto fresh = forwardRun(80, params(0.5, 9));
  Session s(std::make_unique<WalkFilter>(80), params(0.2));
  s.seek(60);
  const auto r = s.setParams(params(0.5, 9), Session::Rerun::FromStart);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->frame, 60u);
  EXPECT_EQ(r->estimate, fresh[60]);
  for (std::size_t k : {0u, 33u, 79u}) EXPECT_EQ(s.seek(k)->estimate, fresh[k]) << k;
}

TEST(Session, EstimateTrackCoversEveryComputedFrame) {
  const auto truth = forwardRun(120, params(0.2));
  Session s(std::make_unique<WalkFilter>(120), params(0.2));
  s.seek(100);  // one jump: the intermediate frames were computed too
  const auto track = s.estimateTrack(100);
  ASSERT_EQ(track.size(), 101u);
  for (const auto& [k, p] : track) ASSERT_EQ(p, truth[k]) << k;
  s.seek(50);
  s.setParams(params(0.7), Session::Rerun::FromCurrentFrame);
  EXPECT_EQ(s.estimateTrack(119).size(), 51u);  // later estimates belonged to the old values
}

TEST(Session, CancelledSeekStopsConsistently) {
  Session s(std::make_unique<WalkFilter>(500), params(0.2));
  int calls = 0;
  const auto r = s.seek(400, [&](std::size_t done, std::size_t total) {
    EXPECT_EQ(total, 401u);
    ++calls;
    return done < 100;
  });
  EXPECT_EQ(r, nullptr);
  EXPECT_EQ(s.current(), 99);
  EXPECT_GT(calls, 1);
  const auto truth = forwardRun(500, params(0.2));
  EXPECT_EQ(s.seek(400)->estimate, truth[400]);
}

TEST(Session, FrameAtTimeAndBadSeeks) {
  Session s(std::make_unique<WalkFilter>(10), params(0.2));
  EXPECT_EQ(s.frameAtTime(0.0), 0u);
  EXPECT_EQ(s.frameAtTime(101.2), 2u);
  EXPECT_EQ(s.frameAtTime(1e9), 9u);
  EXPECT_THROW(s.seek(10), Error);
  ParamSet bad;
  EXPECT_TRUE(bad.setText("alpha_for", "0.3", nullptr));
  SessionOptions o;
  o.max_snapshots = 1;
  EXPECT_THROW(Session(std::make_unique<WalkFilter>(10), bad, o), Error);
}
