// Feature extraction speed on 640x480 (graf img1 resized with INTER_AREA, grey), about 1000
// keypoints. Ours: SURF and U-SURF (hessian 1000, capped at the 1000 strongest), on one
// thread and on two. Peers, measured in the SAME iterations (each iteration runs ours, then
// OpenCV's ORB with 1000 features, then AKAZE, each timed on its own): the machine is shared
// and noisy, so only ratios taken side by side mean anything. Counters:
//   ours_ms, orb_ms, akaze_ms   mean wall time per call
//   x_orb, x_akaze              ours / peer (goal: SURF <= 3x ORB, U-SURF <= 2x ORB)
//   keypoints, orb_keypoints
// The peers run with OpenCV's thread setting of the benchmark (1 or 2 threads), like ours.
// Run: build/bench/bench_features --benchmark_repetitions=5 --benchmark_report_aggregates_only
#include <chrono>
#include <cstdio>
#include <string>

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "monoscope/features.h"

using namespace monoscope;

namespace {

const cv::Mat& benchImage() {
  static const cv::Mat img = [] {
    const std::string path = std::string(MONOSCOPE_SHARED_DATA_DIR) + "/oxford/graf/img1.ppm";
    cv::Mat colour = cv::imread(path);
    if (colour.empty()) {
      // Same scene from opencv-doc when the shared data is absent.
      colour = cv::imread("/usr/share/doc/opencv-doc/examples/data/graf1.png");
    }
    if (colour.empty()) {
      std::fprintf(stderr, "bench_features: no graf image found\n");
      std::exit(1);
    }
    cv::Mat small, grey;
    cv::resize(colour, small, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
    cv::cvtColor(small, grey, cv::COLOR_BGR2GRAY);
    return grey;
  }();
  return img;
}

double msNow() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

void runSideBySide(benchmark::State& st, const FeatureExtractor& ours) {
  const int threads = static_cast<int>(st.range(0));
  const int before = cv::getNumThreads();
  cv::setNumThreads(threads);
  const cv::Mat& img = benchImage();
  const cv::Ptr<cv::ORB> orb = cv::ORB::create(1000);
  const cv::Ptr<cv::AKAZE> akaze = cv::AKAZE::create();
  double oursMs = 0, orbMs = 0, akazeMs = 0;
  std::size_t n = 0, nOrb = 0;
  for (auto _ : st) {
    const double t0 = msNow();
    const FeatureSet f = ours.extract(img);
    const double t1 = msNow();
    benchmark::DoNotOptimize(f.descriptors.data);
    std::vector<cv::KeyPoint> k;
    cv::Mat d;
    orb->detectAndCompute(img, cv::noArray(), k, d);
    const double t2 = msNow();
    nOrb = k.size();
    k.clear();
    akaze->detectAndCompute(img, cv::noArray(), k, d);
    const double t3 = msNow();
    st.SetIterationTime((t1 - t0) / 1000.0);
    oursMs += t1 - t0;
    orbMs += t2 - t1;
    akazeMs += t3 - t2;
    n = f.keypoints.size();
  }
  const double it = static_cast<double>(st.iterations());
  st.counters["ours_ms"] = oursMs / it;
  st.counters["orb_ms"] = orbMs / it;
  st.counters["akaze_ms"] = akazeMs / it;
  st.counters["x_orb"] = oursMs / orbMs;
  st.counters["x_akaze"] = oursMs / akazeMs;
  st.counters["keypoints"] = static_cast<double>(n);
  st.counters["orb_keypoints"] = static_cast<double>(nOrb);
  cv::setNumThreads(before);
}

SurfOptions benchOptions(bool upright) {
  SurfOptions o;
  o.surf_hessian_threshold = 1000;  // about 1900 candidates on this image
  o.surf_max_keypoints = 1000;      // the 1000 strongest, like ORB's 1000 features
  o.surf_upright = upright;
  return o;
}

void BM_Surf(benchmark::State& st) {
  static const SurfExtractor surf(benchOptions(false));
  runSideBySide(st, surf);
}
void BM_USurf(benchmark::State& st) {
  static const SurfExtractor usurf(benchOptions(true));
  runSideBySide(st, usurf);
}

}  // namespace

// Argument: OpenCV threads (ours and the peers). 1 = single-threaded, 2 = both cores.
BENCHMARK(BM_Surf)->ArgName("threads")->Arg(1)->Arg(2)->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_USurf)->ArgName("threads")->Arg(1)->Arg(2)->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);

BENCHMARK_MAIN();
