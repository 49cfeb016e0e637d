// Monoscope: local image features behind one interface.
//
// * SurfExtractor: our SURF (Bay, Tuytelaars, Van Gool, "SURF: Speeded Up Robust Features",
//   ECCV 2006; Bay, Ess, Tuytelaars, Van Gool, CVIU 110(3), 2008). Debian's OpenCV has no
//   xfeatures2d, so this is written here from the papers:
//   - an integral image of the 8-bit grey image;
//   - the Fast-Hessian detector: box-filter approximations Dxx, Dyy, Dxy of the Gaussian second
//     derivatives, det = Dxx·Dyy − (0.9·Dxy)² (Bay's weight on the raw box sums), intensities
//     0..255, every box sum divided by 2L²/9 (the area of one positive Dxx lobe in the
//     continuum limit; Bay's normalisation by L² times 4.5). Scale normalisation is exact and
//     thresholds land close to OpenCV-contrib's SURF, which divides each lobe by its own area:
//     on graf img1 at 640x480 its hessian 400 gives 2019 keypoints, ours about 2700. (OpenCV's
//     per-lobe areas make its effective Dxy weight 1.5 rather than 0.9; we keep the paper's.);
//   - filter sizes: octave o (0-based) has layers L = b_o + k·6·2^o, k = 0 .. intervals+1, with
//     b_0 = 9 and b_(o+1) = b_o + (intervals−1)·6·2^o, sampled every init_step·2^o pixels. With
//     2 intervals this is exactly the paper's 9-15-21-27, 15-27-39-51, 27-51-75-99 layout; for
//     other interval counts the octaves still tile the scale axis without overlap or gaps
//     (3 intervals: detection at 15 21 27 | 33 45 57 | 69 93 117 | ...). Every L is 3·(odd):
//     the lobes are whole pixels and the filters are centred on a pixel;
//   - a threshold on det, 3x3x3 non-maximum suppression on the layers 1..intervals of each
//     octave, and one Newton step of a 3-D quadratic fit (Brown and Lowe 2002) for sub-pixel,
//     sub-scale position (rejected when the step leaves the 3x3x3 cube);
//   - orientation: Haar responses (size 4s) at the 113 grid points (spacing s) inside a circle
//     of radius 6s, Gaussian weighted (σ = 2s); a window of π/3 slides in 5° steps and the
//     longest summed vector gives the angle;
//   - descriptor: a 20s square aligned to the orientation, 4x4 subregions of 5x5 samples
//     (spacing s) of Haar responses of size 2s, Gaussian weighted (σ = 3.3s) and rotated into
//     the keypoint's frame, each subregion giving (Σdx, Σdy, Σ|dx|, Σ|dy|): 64-D, unit length.
//     Extended (128-D): Σdx, Σ|dx| split by the sign of dy and Σdy, Σ|dy| by the sign of dx.
//     Samples are read at the nearest pixel (no per-sample interpolation); a sample whose Haar
//     box leaves the image contributes zero (never a read outside the integral image).
//   - U-SURF (upright): no orientation, angle 0, the descriptor in image axes.
//
// KEYPOINT CONVENTIONS (all extractors):
//   pt        pixel coordinates, (0, 0) the centre of the top-left pixel;
//   size      OpenCV's convention for SURF: the box-filter side L (9 for the first layer), so
//             the scale is s = 1.2·size/9 and the region a circle of radius size/2;
//   angle     degrees in [0, 360), atan2(dy, dx) in image coordinates (y down): rotating the
//             image by +a with the usual image-coordinate rotation adds a; U-SURF gives 0;
//   response  SURF: det of the Hessian at the detected sample;
//   octave    SURF: the octave index 0..octaves−1;
//   class_id  THE SIGN OF THE LAPLACIAN (trace of the Hessian, Dxx + Dyy) for SURF: +1 for a
//             dark blob on a bright background, −1 for a bright blob on a dark background,
//             as OpenCV-contrib's SURF stores it. Two keypoints of opposite sign never match,
//             so a matcher may skip those pairs. 0 = unknown (SIFT, ORB, AKAZE).
// Keypoints are returned strongest first (response descending; ties by y, x, size), so the
// order does not depend on the number of threads.
//
// INPUT: CV_8U grey is used as is; 3- or 4-channel images are converted to grey (BGR/BGRA, as
// cv::imread gives them); CV_16U is scaled by 1/257; CV_32F and CV_64F are taken to hold
// intensities in [0, 1] and scaled by 255 (saturating). Other depths, other channel counts,
// an empty image and images above kMaxFeatureImagePixels throw monoscope::Error. Images too
// small for the first filter give no keypoints (not an error).
//
// THREADS: the work runs through cv::parallel_for_, i.e. on cv::getNumThreads() threads
// (OpenCV's setting; cv::setNumThreads(1) makes it single-threaded). Results do not depend on
// the thread count.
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
