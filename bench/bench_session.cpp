// Stepping and seeking a session on the demo log (issue 9: one step <= 100 ms, any seek <= 1 s).
// Peer, same run: seeking by re-running from the start (what a tool without snapshots does);
// the ratio is reported as the counter "speedup_vs_rerun".
//
//   build/bench/bench_session [--benchmark_filter=...]
// Estimator: MCL (session_estimator=mcl) on the simulator's demo log (generated once into the
// demo cache; the first run takes ~15 s longer).
#include <chrono>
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

ParamSet mclParams() {
  ParamSet p;
  p.setOrThrow("session_estimator", std::string("mcl"));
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

static void BM_StepForward(benchmark::State& st) {
  auto s = makeSession(mclParams());
  s->seek(0);
  for (auto _ : st) {
    if (!s->next()) {
      st.PauseTiming();
      s->seek(0);
      st.ResumeTiming();
    }
  }
  st.counters["frames"] = static_cast<double>(s->frameCount());
}
BENCHMARK(BM_StepForward)->Unit(benchmark::kMillisecond);

// Worst-case seek: from the last frame back to the frame just before a snapshot boundary.
static void BM_SeekAnywhere(benchmark::State& st) {
  auto s = makeSession(mclParams());
  const std::size_t n = s->frameCount();
  s->seek(n - 1);  // every snapshot exists
  auto peer = makeSession(mclParams());
  double ours = 0, theirs = 0;
  std::size_t i = 0;
  const std::size_t K = SessionParams::fromParams(mclParams()).session_snapshot_every;
  for (auto _ : st) {
    const std::size_t target = ((i * 97) % (n / K)) * K + (K - 1);  // K-1 frames past a snapshot
    const std::size_t back = (target + n / 2) % n;
    st.PauseTiming();
    s->seek(back);
    // The peer re-runs from the start: a fresh session each time.
    theirs += seconds([&] {
      peer = makeSession(mclParams());
      peer->seek(std::min(target, n - 1));
    });
    st.ResumeTiming();
    ours += seconds([&] { s->seek(std::min(target, n - 1)); });
    ++i;
  }
  st.counters["speedup_vs_rerun"] = ours > 0 ? theirs / ours : 0;
  st.counters["ours_ms"] = 1e3 * ours / static_cast<double>(i);
  st.counters["rerun_ms"] = 1e3 * theirs / static_cast<double>(i);
}
BENCHMARK(BM_SeekAnywhere)->Unit(benchmark::kMillisecond)->Iterations(10);

BENCHMARK_MAIN();
