// Simulator speed. Ours: ray casting one 640x480 frame of the loop world (every wall and the
// floor, bilinear, mip-mapped), and generating a whole 300-frame log (render, noise, PNG,
// native files) with 2 threads; the acceptance is at most 30 s for 300 frames. Peer: OpenCV's
// cv::warpPerspective rendering one textured wall (a homography, bilinear) into a 640x480
// image, measured in the same run; the counter "ratio_to_warp" is ours / peer per frame.
#include <chrono>
#include <filesystem>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include "monoscope/simulator.h"

using namespace monoscope;

namespace {

struct Setup {
  SimulatorOptions o;
  SimWorld world;
  PinholeCamera cam;
  CameraMount mount;
  std::vector<Pose2> truth;
  Setup() : world(makeWorld(o)), cam(simulatorCamera(o)), mount(simulatorMount(o)), truth(makeTrajectory(o)) {}
};

Setup& setup() {
  static Setup s;
  return s;
}

double peerWarpSeconds(int reps) {
  const cv::Mat& tex = setup().world.textures[0][0];
  // The homography of a wall seen obliquely: the texture's corners to a trapezoid.
  const std::vector<cv::Point2f> src{{0, 0}, {static_cast<float>(tex.cols), 0},
                                     {static_cast<float>(tex.cols), static_cast<float>(tex.rows)},
                                     {0, static_cast<float>(tex.rows)}};
  const std::vector<cv::Point2f> dst{{-80, 40}, {700, -60}, {700, 560}, {-80, 430}};
  const cv::Mat H = cv::getPerspectiveTransform(src, dst);
  cv::Mat out;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < reps; ++i) {
    cv::warpPerspective(tex, out, H, cv::Size(640, 480), cv::INTER_LINEAR, cv::BORDER_WRAP);
    benchmark::DoNotOptimize(out.data);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
}

}  // namespace

static void BM_RenderFrame(benchmark::State& st) {
  Setup& s = setup();
  SimRenderer r(s.world, s.cam, s.mount);
  const Rng base(1);
  std::size_t k = 0;
  double ours = 0;
  long n = 0;
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat img = r.render(s.truth[k % s.truth.size()], st.range(0) ? 2.0 : 0.0, &base, k);
    ours += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++n;
    benchmark::DoNotOptimize(img.data);
    k += 7;
  }
  const double peer = peerWarpSeconds(20);
  st.counters["ours_ms"] = 1e3 * ours / static_cast<double>(n);
  st.counters["warp_ms"] = 1e3 * peer;
  st.counters["ratio_to_warp"] = ours / static_cast<double>(n) / peer;
}
BENCHMARK(BM_RenderFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

static void BM_OpenCvWarpPerspectivePeer(benchmark::State& st) {
  for (auto _ : st) benchmark::DoNotOptimize(peerWarpSeconds(1));
}
BENCHMARK(BM_OpenCvWarpPerspectivePeer)->Unit(benchmark::kMillisecond);

// The acceptance figure: a 300-frame log, 2 threads, to a temporary folder.
static void BM_Generate300FrameLog(benchmark::State& st) {
  SimulatorOptions o;
  o.sim_frames = 300;
  o.sim_threads = 2;
  const std::string dir =
      (std::filesystem::temp_directory_path() / "monoscope-bench-simulator").string();
  double secs = 0;
  for (auto _ : st) {
    std::filesystem::remove_all(dir);
    const auto t0 = std::chrono::steady_clock::now();
    simulateLog(o, dir);
    secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  std::filesystem::remove_all(dir);
  const double peer = peerWarpSeconds(20);
  st.counters["seconds_per_300_frames"] = secs;
  st.counters["meets_30s"] = secs <= 30.0 ? 1 : 0;
  st.counters["ratio_to_warp_per_frame"] = secs / 300.0 / peer;
}
BENCHMARK(BM_Generate300FrameLog)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

BENCHMARK_MAIN();
