// monoscope-cli features-eval: repeatability and matching score of the feature extractors on
// Oxford image pairs (the table of docs/features.md).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "cli.h"
#include "monoscope/error.h"
#include "monoscope/feature_evaluation.h"
#include "monoscope/features.h"

namespace monoscope::cli {
namespace {

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::string imagePath(const std::string& dir, int k) {
  for (const char* ext : {".ppm", ".pgm", ".png", ".jpg"}) {
    const std::string p = dir + "/img" + std::to_string(k) + ext;
    if (std::filesystem::exists(p)) return p;
  }
  throw Error(dir + ": no img" + std::to_string(k) + ".{ppm,pgm,png,jpg}");
}

const char* displayName(const std::string& n) {
  if (n == "surf") return "SURF";
  if (n == "usurf") return "U-SURF";
  if (n == "sift") return "SIFT";
  if (n == "orb") return "ORB";
  if (n == "akaze") return "AKAZE";
  return n.c_str();
}

int runEval(const Args& a) {
  const ParamSet p = paramsFromArgs(a);
  const std::string data = a.valueOr("data", "../shared/data/oxford");
  const std::vector<std::string> detectors =
      splitList(a.valueOr("detectors", "surf,usurf,sift,akaze,orb"));
  const std::vector<std::string> pairs =
      splitList(a.valueOr("pairs", "graf:2,graf:4,boat:2,boat:4,bikes:2,bikes:4"));
  if (detectors.empty()) throw UsageError("--detectors: empty list");
  if (pairs.empty()) throw UsageError("--pairs: empty list");
  struct PairSpec {
    std::string seq;
    int k;
  };
  std::vector<PairSpec> specs;
  for (const std::string& s : pairs) {
    const auto c = s.find(':');
    int k = 0;
    try {
      k = c == std::string::npos ? 0 : std::stoi(s.substr(c + 1));
    } catch (const std::exception&) {
      k = 0;
    }
    if (c == std::string::npos || k < 2 || k > 6)
      throw UsageError("--pairs: '" + s + "' is not SEQUENCE:N with N in 2..6");
    specs.push_back({s.substr(0, c), k});
  }
  std::vector<std::unique_ptr<FeatureExtractor>> ex;
  for (const std::string& d : detectors) ex.push_back(makeFeatureExtractor(d, p));

  // results[pair][detector]
  std::vector<std::vector<HomographyEvaluation>> res(specs.size());
  std::map<std::string, cv::Mat> images;
  auto load = [&](const std::string& path) -> const cv::Mat& {
    auto it = images.find(path);
    if (it != images.end()) return it->second;
    cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (m.empty()) throw Error(path + ": cannot read the image");
    return images.emplace(path, m).first->second;
  };
  for (std::size_t pi = 0; pi < specs.size(); ++pi) {
    const std::string dir = data + "/" + specs[pi].seq;
    const cv::Mat& im1 = load(imagePath(dir, 1));
    const cv::Mat& im2 = load(imagePath(dir, specs[pi].k));
    const cv::Matx33d H = readHomography(dir + "/H1to" + std::to_string(specs[pi].k) + "p");
    for (std::size_t di = 0; di < ex.size(); ++di) {
      std::fprintf(stderr, "%s 1-%d: %s\n", specs[pi].seq.c_str(), specs[pi].k,
                   ex[di]->name().c_str());
      const FeatureSet f1 = ex[di]->extract(im1), f2 = ex[di]->extract(im2);
      res[pi].push_back(evaluateHomographyPair(f1, f2, H));
    }
  }
  auto table = [&](const char* title, auto value) {
    std::printf("\n%s\n\n| pair |", title);
    for (const std::string& d : detectors) std::printf(" %s |", displayName(d));
    std::printf("\n|---|");
    for (std::size_t i = 0; i < detectors.size(); ++i) std::printf("---:|");
    std::printf("\n");
    std::vector<double> sum(detectors.size(), 0.0);
    for (std::size_t pi = 0; pi < specs.size(); ++pi) {
      std::printf("| %s 1-%d |", specs[pi].seq.c_str(), specs[pi].k);
      for (std::size_t di = 0; di < detectors.size(); ++di) {
        const double v = value(res[pi][di]);
        sum[di] += v;
        std::printf(" %.3f |", v);
      }
      std::printf("\n");
    }
    std::printf("| mean |");
    for (std::size_t di = 0; di < detectors.size(); ++di)
      std::printf(" %.3f |", sum[di] / static_cast<double>(specs.size()));
    std::printf("\n");
  };
  table("Repeatability (overlap error < 40%, one-to-one, / min common keypoints)",
        [](const HomographyEvaluation& e) { return e.repeatability; });
  table("Matching score (NN descriptor matches within 3 px / min common keypoints)",
        [](const HomographyEvaluation& e) { return e.matchingScore; });
  std::printf("\nKeypoints (image 1 / image N, all; common part in brackets)\n\n| pair |");
  for (const std::string& d : detectors) std::printf(" %s |", displayName(d));
  std::printf("\n|---|");
  for (std::size_t i = 0; i < detectors.size(); ++i) std::printf("---:|");
  std::printf("\n");
  for (std::size_t pi = 0; pi < specs.size(); ++pi) {
    std::printf("| %s 1-%d |", specs[pi].seq.c_str(), specs[pi].k);
    for (const HomographyEvaluation& e : res[pi])
      std::printf(" %d / %d (%d / %d) |", e.keypoints1, e.keypoints2, e.common1, e.common2);
    std::printf("\n");
  }
  return std::fflush(stdout) == 0 ? 0 : 1;
}

Command makeCommand() {
  Command c;
  c.name = "features-eval";
  c.summary = "repeatability and matching score of the feature extractors on Oxford pairs";
  c.usage =
      "monoscope-cli features-eval [--data DIR] [--detectors surf,usurf,sift,akaze,orb] "
      "[--pairs graf:2,graf:4,...] [--set name=value]";
  c.details =
      "DIR holds the Oxford sequences (DIR/graf/img1.ppm ... DIR/graf/H1to2p ...); the default\n"
      "is ../shared/data/oxford, i.e. run it from the project's root. Each pair is image 1 of\n"
      "the sequence against image N. Prints Markdown tables (the ones of docs/features.md):\n"
      "repeatability and matching score in the protocol of Mikolajczyk et al. 2005 (see\n"
      "core/include/monoscope/feature_evaluation.h), and keypoint counts. Extractors use the\n"
      "current parameters (SURF: surf_*; SIFT/ORB/AKAZE: features_max_keypoints, 0 = OpenCV's\n"
      "defaults with ORB at 1000).";
  c.options = {{"data", 1, false, "DIR", "Oxford data directory"},
               {"detectors", 1, false, "LIST", "comma-separated extractor names"},
               {"pairs", 1, false, "LIST", "comma-separated SEQUENCE:N (N in 2..6)"}};
  for (auto& o : paramOptions()) c.options.push_back(o);
  c.run = runEval;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
