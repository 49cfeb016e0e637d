// Stepping and seeking a session on the demo log (issue 9: one step <= 100 ms, any seek <= 1 s),
// for the estimators the GUI steps on it: mcl and slam.
// Peer, same run: seeking by re-running from the start (what a tool without snapshots does);
// the ratio is reported as the counter "speedup_vs_rerun".
//
//   build/bench/bench_session [--benchmark_filter=...]
//
// * StepForward: one step (the next frame, never computed before under these parameters).
// * SeekRevisit: seeking back to frames already computed once, with the result cache off
//   (session_cached_results=1), so each seek restores a snapshot and re-runs up to
//   session_snapshot_every - 1 frames: the worst case of a revisit. Counters: mean_ms, max_ms.
// * SeekFirstVisit: a fresh session seeking to the last frame: every frame is computed once
//   (the log has to be run to get there); counter total_ms.
// The demo log is generated once into the demo cache; the first run takes ~15 s longer.
#include <algorithm>
#include <chrono>
#include <functional>
#include <memory>

#include <benchmark/benchmark.h>

#include "monoscope/estimators.h"
#include "monoscope/simulator.h"

using namespace monoscope;

namespace {

std::shared_ptr<const Dataset> demo() {
  static std::shared_ptr<const Dataset> d = [] {
    ParamSet p;
    return std::shared_ptr<const Dataset>(openDataset(ensureDemoLog(p)));
  }();
  return d;
}

ParamSet params(const char* estimator, bool cacheResults = true) {
  ParamSet p;
  p.setOrThrow("session_estimator", std::string(estimator));
  if (!cacheResults) p.setOrThrow("session_cached_results", 1.0);
  return p;
}

std::unique_ptr<Session> makeSession(const ParamSet& p) {
  const auto sp = SessionParams::fromParams(p);
  return std::make_unique<Session>(makeEstimator(sp.session_estimator, demo()), p, sp.sessionOptions());
}

double seconds(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

static void BM_StepForward(benchmark::State& st, const char* estimator) {
  auto s = makeSession(params(estimator));
  s->seek(0);
  for (auto _ : st) {
    if (!s->next()) {
      st.PauseTiming();
      s = makeSession(params(estimator));  // a fresh session: the next steps are new work
      s->seek(0);
      st.ResumeTiming();
    }
  }
  st.counters["frames"] = static_cast<double>(s->frameCount());
}
BENCHMARK_CAPTURE(BM_StepForward, mcl, "mcl")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_StepForward, slam, "slam")->Unit(benchmark::kMillisecond);

// Revisits: from half the log away to the frame just before a snapshot boundary.
static void BM_SeekRevisit(benchmark::State& st, const char* estimator) {
  const ParamSet p = params(estimator, /*cacheResults=*/false);
  auto s = makeSession(p);
  const std::size_t n = s->frameCount();
  s->seek(n - 1);  // every snapshot exists
  double ours = 0, theirs = 0, worst = 0;
  std::size_t i = 0;
  const std::size_t K = SessionParams::fromParams(p).session_snapshot_every;
  for (auto _ : st) {
    const std::size_t target = std::min(((i * 97) % (n / K)) * K + (K - 1), n - 1);
    const std::size_t from = (target + n / 2) % n;
    st.PauseTiming();
    s->seek(from);
    // The peer re-runs from the start: a fresh session each time.
    theirs += seconds([&] { makeSession(p)->seek(target); });
    st.ResumeTiming();
    const double t = seconds([&] { s->seek(target); });
    ours += t;
    worst = std::max(worst, t);
    ++i;
  }
  st.counters["speedup_vs_rerun"] = ours > 0 ? theirs / ours : 0;
  st.counters["mean_ms"] = 1e3 * ours / static_cast<double>(i);
  st.counters["max_ms"] = 1e3 * worst;
  st.counters["rerun_ms"] = 1e3 * theirs / static_cast<double>(i);
}
BENCHMARK_CAPTURE(BM_SeekRevisit, mcl, "mcl")->Unit(benchmark::kMillisecond)->Iterations(10);
BENCHMARK_CAPTURE(BM_SeekRevisit, slam, "slam")->Unit(benchmark::kMillisecond)->Iterations(10);

static void BM_SeekFirstVisit(benchmark::State& st, const char* estimator) {
  double total = 0;
  for (auto _ : st) {
    st.PauseTiming();
    auto s = makeSession(params(estimator));
    st.ResumeTiming();
    total += seconds([&] { s->seek(s->frameCount() - 1); });
  }
  st.counters["total_ms"] = 1e3 * total / static_cast<double>(st.iterations());
}
BENCHMARK_CAPTURE(BM_SeekFirstVisit, mcl, "mcl")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_SeekFirstVisit, slam, "slam")->Unit(benchmark::kMillisecond)->Iterations(1);

BENCHMARK_MAIN();
