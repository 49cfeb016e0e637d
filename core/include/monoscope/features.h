// Monoscope: local image features behind one interface: our SURF and U-SURF (Bay, Tuytelaars,
// Van Gool, "SURF: Speeded Up Robust Features", ECCV 2006; Bay, Ess, Tuytelaars, Van Gool,
// CVIU 110(3), 2008; written here since Debian's OpenCV has no xfeatures2d) and OpenCV's SIFT,
// ORB and AKAZE.
//
//   std::unique_ptr<FeatureExtractor> ex = makeFeatureExtractor(params);  // features_detector
//   FeatureSet f = ex->extract(image);   // keypoints strongest first, descriptors row by row
//
// Keypoints follow OpenCV's conventions (pt in pixels, (0, 0) the centre of the top-left pixel;
// size = SURF's box-filter side; angle in degrees); SURF's class_id is the sign of the
// Laplacian (+1 / -1; 0 = unknown), which matchers use as a gate. Grey, colour, 16-bit and float
// images are accepted (other inputs throw Error). The work runs through cv::parallel_for_;
// results do not depend on the thread count. docs/features.md describes the detector, the
// descriptor, the conventions and the measured figures.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "monoscope/params.h"

// SURF's parameters: the single definition (see params.h).
#define MONOSCOPE_SURF_PARAMS(REAL, INT, BOOL, CHOICE)                                         \
  REAL(surf_hessian_threshold, 400.0, 0.0, 1.0e9, "",                                           \
       "SURF: minimum determinant of the box-filter Hessian (intensities 0..255, responses "     \
       "normalised by the filter area, as OpenCV-contrib's SURF); lower gives more keypoints")   \
  INT(surf_octaves, 4, 1, 6, "", "SURF: number of octaves (each doubles the scale)")             \
  INT(surf_intervals, 3, 1, 6, "",                                                              \
      "SURF: scale layers per octave where maxima are searched (the octave has intervals+2 "     \
      "filter layers)")                                                                         \
  INT(surf_init_step, 1, 1, 8, "px",                                                            \
      "SURF: sampling step of the first octave in pixels, doubled every octave")                \
  BOOL(surf_upright, false,                                                                     \
       "SURF: upright U-SURF, no orientation assignment (faster, more distinctive when the "     \
       "camera does not roll)")                                                                 \
  BOOL(surf_extended, false, "SURF: 128-D extended descriptor instead of 64-D")                \
  INT(surf_max_keypoints, 0, 0, 10000000, "",                                                   \
      "SURF: keep only the N strongest keypoints (0 = keep all)")

// Which extractor, and the cap for OpenCV's detectors.
#define MONOSCOPE_FEATURES_PARAMS(REAL, INT, BOOL, CHOICE)                                     \
  CHOICE(features_detector, "surf", "surf|usurf|sift|orb|akaze",                               \
         "Feature extractor: surf and usurf (upright) are ours; sift, orb and akaze are "        \
         "OpenCV's, for comparison")                                                            \
  INT(features_max_keypoints, 0, 0, 10000000, "",                                            \
      "OpenCV SIFT, ORB and AKAZE: keep the N strongest keypoints (0 = all; ORB needs a cap "    \
      "and uses 1000 then). SURF has its own surf_max_keypoints")

namespace monoscope {

// Images with more pixels than this are refused (the integral image alone would need 4 bytes
// per pixel; the box sums are exact for any box below 2^32/255 pixels).
constexpr std::int64_t kMaxFeatureImagePixels = std::int64_t{1} << 28;

struct SurfOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_SURF_PARAMS)

  static ParamModule paramModule();
  static SurfOptions fromParams(const ParamSet& p);
  void toParams(ParamSet* p) const;
  bool IsValid(std::string* why) const;
};

struct FeaturesOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_FEATURES_PARAMS)

  static ParamModule paramModule();
  static FeaturesOptions fromParams(const ParamSet& p);
  bool IsValid(std::string* why) const;
};

// Wall-clock times of one call, in milliseconds. detect_ms includes the grey conversion and
// (SURF) the integral image; describe_ms includes the orientation. OpenCV's detectors run
// detection and description in one call: their detect_ms is 0 and describe_ms the whole.
struct FeatureTiming {
  double detect_ms = 0.0;
  double describe_ms = 0.0;
  double total_ms = 0.0;
};

// One image's features: the per-frame result of an extractor.
struct FeatureSet {
  std::string extractor;                // "surf", "usurf", "sift", "orb", "akaze"
  cv::Size imageSize;                   // of the input image
  std::vector<cv::KeyPoint> keypoints;  // conventions at the top of this file
  // One row per keypoint, in the same order. SURF and SIFT: CV_32F, L2 distance.
  // ORB and AKAZE: CV_8U bytes of a binary string, Hamming distance. Empty when the extractor
  // was asked to detect only, or when there are no keypoints (then 0 rows, the right type).
  cv::Mat descriptors;
  int normType = cv::NORM_L2;           // cv::NORM_L2 or cv::NORM_HAMMING
  FeatureTiming timing;
};

class FeatureExtractor {
 public:
  virtual ~FeatureExtractor() = default;
  // The factory name: "surf", "usurf", "sift", "orb", "akaze".
  virtual std::string name() const = 0;
  virtual int descriptorSize() const = 0;   // elements per row: 64/128, 128, 32, 61
  virtual int descriptorType() const = 0;   // CV_32F or CV_8U
  virtual int normType() const = 0;         // cv::NORM_L2 or cv::NORM_HAMMING

  // Detects keypoints and computes their descriptors. `mask` (optional, CV_8U, the image's
  // size) keeps only keypoints whose centre pixel is non-zero. Throws Error on bad input.
  virtual FeatureSet extract(const cv::Mat& image, const cv::Mat& mask = cv::Mat()) const = 0;
  // Keypoints only (no descriptors: SURF skips the descriptor but still assigns orientations).
  virtual FeatureSet detect(const cv::Mat& image, const cv::Mat& mask = cv::Mat()) const = 0;
  // Descriptors at given keypoints (e.g. detected in another image and mapped here).
  // SURF recomputes each orientation (unless upright), as OpenCV-contrib's SURF does; it
  // drops keypoints whose centre is outside the image or whose size is not in (0, 6000].
  // OpenCV's extractors may drop keypoints too. The returned keypoints match the rows.
  virtual FeatureSet describe(const cv::Mat& image,
                              const std::vector<cv::KeyPoint>& keypoints) const = 0;
};

// Our SURF and U-SURF.
class SurfExtractor final : public FeatureExtractor {
 public:
  explicit SurfExtractor(const SurfOptions& o = SurfOptions());  // throws Error if invalid
  std::string name() const override { return opt_.surf_upright ? "usurf" : "surf"; }
  int descriptorSize() const override { return opt_.surf_extended ? 128 : 64; }
  int descriptorType() const override { return CV_32F; }
  int normType() const override { return cv::NORM_L2; }
  FeatureSet extract(const cv::Mat& image, const cv::Mat& mask = cv::Mat()) const override;
  FeatureSet detect(const cv::Mat& image, const cv::Mat& mask = cv::Mat()) const override;
  FeatureSet describe(const cv::Mat& image,
                      const std::vector<cv::KeyPoint>& keypoints) const override;
  const SurfOptions& options() const { return opt_; }

 private:
  FeatureSet run(const cv::Mat& image, const cv::Mat& mask, bool describe) const;
  SurfOptions opt_;
};

// The names makeFeatureExtractor accepts, in display order.
const std::vector<std::string>& featureExtractorNames();

// By name: "surf" and "usurf" take SurfOptions from `p` ("usurf" forces surf_upright = true,
// "surf" forces it false); "sift", "orb", "akaze" are OpenCV's with its defaults, capped at
// features_max_keypoints. Throws Error for an unknown name (listing the valid ones).
std::unique_ptr<FeatureExtractor> makeFeatureExtractor(const std::string& name,
                                                       const ParamSet& p);
// The same with every parameter at its default.
std::unique_ptr<FeatureExtractor> makeFeatureExtractor(const std::string& name);
// The one chosen by the features_detector parameter.
std::unique_ptr<FeatureExtractor> makeFeatureExtractor(const ParamSet& p);

// The 8-bit grey image every extractor works on (conversion rules at the top of this file).
// Throws Error for an empty image, an unsupported type, or more than kMaxFeatureImagePixels.
cv::Mat toGray8(const cv::Mat& image);

// OpenCV FileStorage (YAML or XML by extension): nodes "extractor", "image_width",
// "image_height", "keypoints" (written with cv::write), "descriptors" (a cv::Mat), "norm"
// ("L2" or "HAMMING") and "total_ms". Throws Error naming the file when it cannot write.
void writeFeatures(const std::string& path, const FeatureSet& f);
// Reads what writeFeatures wrote (timing: total_ms only). Throws Error naming the file.
FeatureSet readFeatures(const std::string& path);

}  // namespace monoscope
