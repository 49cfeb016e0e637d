// monoscope-cli features: detect and describe local features in one image, write them as
// OpenCV FileStorage YAML.
#include <cstdio>
#include <iostream>

#include <opencv2/imgcodecs.hpp>

#include "cli.h"
#include "monoscope/error.h"
#include "monoscope/features.h"

namespace monoscope::cli {
namespace {

constexpr long long kDefaultMaxPixels = 8192LL * 8192LL;

int runFeatures(const Args& a) {
  ParamSet p = paramsFromArgs(a);
  std::string detector = FeaturesOptions::fromParams(p).features_detector;
  if (a.has("detector")) {
    std::string why;
    if (!p.setText("features_detector", a.value("detector"), &why))
      throw UsageError("--detector: " + why);
    detector = a.value("detector");
  }
  if (!a.has("out")) throw UsageError("missing required option --out");
  const std::string in = a.positionals().at(0);
  const std::string out = a.value("out");
  // IMREAD_UNCHANGED keeps 16-bit and alpha images as they are: the extractor converts them.
  cv::Mat image;
  try {
    image = cv::imread(in, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(in + ": cannot read the image: " + e.what());
  }
  if (image.empty()) throw Error(in + ": cannot read the image (missing or not an image)");
  // The work and the YAML grow with the pixels (a 16000 x 16000 image: about 10^6 keypoints,
  // hundreds of MB of text): bounded, unless the user asks for more.
  const long long maxPixels = a.has("max-pixels") ? a.integer("max-pixels") : kDefaultMaxPixels;
  if (maxPixels <= 0) throw UsageError("--max-pixels must be > 0");
  if (static_cast<long long>(image.cols) * image.rows > maxPixels)
    throw Error(in + ": the image is " + std::to_string(image.cols) + " x " +
                std::to_string(image.rows) + " pixels, above the limit of " +
                std::to_string(maxPixels) + " (--max-pixels; the default is 8192 x 8192)");
  const auto extractor = makeFeatureExtractor(detector, p);
  FeatureSet f;
  try {
    f = extractor->extract(image);
  } catch (const Error& e) {
    throw Error(in + ": " + e.what());
  }
  writeFeatures(out, f);
  std::printf("%s: %zu keypoints, %d-D descriptors, %.2f ms (detect %.2f ms, describe %.2f ms)\n",
              f.extractor.c_str(), f.keypoints.size(), extractor->descriptorSize(),
              f.timing.total_ms, f.timing.detect_ms, f.timing.describe_ms);
  return std::fflush(stdout) == 0 ? 0 : 1;
}

Command makeCommand() {
  Command c;
  c.name = "features";
  c.summary = "detect and describe local features (SURF, U-SURF, SIFT, ORB, AKAZE)";
  c.usage =
      "monoscope-cli features --detector surf|usurf|sift|orb|akaze [--set name=value] IMAGE "
      "--out FILE.yml";
  c.details =
      "Writes OpenCV FileStorage (YAML, or XML for .xml) with the nodes 'keypoints' (written\n"
      "with cv::write: x, y, size, angle, response, octave, class_id per keypoint),\n"
      "'descriptors' (one row per keypoint: CV_32F for surf/usurf/sift, CV_8U for the binary\n"
      "orb/akaze), 'norm' (L2 or HAMMING), 'extractor', 'image_width', 'image_height' and\n"
      "'total_ms'. For SURF, class_id holds the sign of the Laplacian (+1/-1); 0 for the others.\n"
      "Prints the keypoint count and the time taken. Colour, 16-bit and float images are\n"
      "converted to 8-bit grey. SURF options: surf_hessian_threshold, surf_octaves,\n"
      "surf_intervals, surf_init_step, surf_extended, surf_max_keypoints (see\n"
      "'monoscope-cli params'); features_max_keypoints caps SIFT, ORB and AKAZE. Images above\n"
      "--max-pixels are refused. The file is written in full or not at all (it is read back\n"
      "before it replaces FILE).";
  c.options = {{"detector", 1, false, "NAME",
                "surf, usurf, sift, orb or akaze (default: the features_detector parameter)"},
               {"out", 1, false, "FILE.yml", "output file (required)"},
               {"max-pixels", 1, false, "N", "refuse larger images (default 67108864 = 8192^2)"}};
  for (auto& o : paramOptions()) c.options.push_back(o);
  c.minPositionals = 1;
  c.maxPositionals = 1;
  c.run = runFeatures;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
