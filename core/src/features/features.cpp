// Feature extractors: options, the factory, the grey conversion, FileStorage I/O.
#include <algorithm>
#include <fstream>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "features/opencv_extractors.h"
#include "monoscope/atomic_file.h"
#include "monoscope/error.h"
#include "monoscope/features.h"

namespace monoscope {

// ---------------------------------------------------------------- options

ParamModule SurfOptions::paramModule() {
  return {"surf", "SURF features", MONOSCOPE_PARAM_DEFS(MONOSCOPE_SURF_PARAMS, "surf"), {}};
}

SurfOptions SurfOptions::fromParams(const ParamSet& p_) {
  SurfOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_SURF_PARAMS)
  return o_;
}

void SurfOptions::toParams(ParamSet* p) const {
  ParamSet& p_ = *p;
  const SurfOptions& o_ = *this;
  MONOSCOPE_WRITE_PARAMS(MONOSCOPE_SURF_PARAMS)
}

bool SurfOptions::IsValid(std::string* why_) const {
  const SurfOptions& o_ = *this;
  MONOSCOPE_VALIDATE_FIELDS(MONOSCOPE_SURF_PARAMS)
  return true;
}

ParamModule FeaturesOptions::paramModule() {
  return {"features", "Features",
          MONOSCOPE_PARAM_DEFS(MONOSCOPE_FEATURES_PARAMS, "features"), {}};
}

FeaturesOptions FeaturesOptions::fromParams(const ParamSet& p_) {
  FeaturesOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_FEATURES_PARAMS)
  return o_;
}

bool FeaturesOptions::IsValid(std::string* why_) const {
  const FeaturesOptions& o_ = *this;
  MONOSCOPE_VALIDATE_FIELDS(MONOSCOPE_FEATURES_PARAMS)
  return true;
}

// ---------------------------------------------------------------- input

namespace {
std::string typeText(const cv::Mat& m) {
  static const char* const depths[] = {"8U", "8S", "16U", "16S", "32S", "32F", "64F", "16F"};
  return std::string("CV_") + depths[m.depth()] + "C" + std::to_string(m.channels());
}
}  // namespace

cv::Mat toGray8(const cv::Mat& image) {
  if (image.empty()) throw Error("feature extraction: the image is empty");
  const std::int64_t pixels = static_cast<std::int64_t>(image.rows) * image.cols;
  if (pixels > kMaxFeatureImagePixels)
    throw Error("feature extraction: the image is " + std::to_string(image.cols) + "x" +
                std::to_string(image.rows) + " (" + std::to_string(pixels) +
                " pixels); at most " + std::to_string(kMaxFeatureImagePixels) +
                " pixels are supported (downscale it first)");
  const int ch = image.channels();
  if (ch != 1 && ch != 3 && ch != 4)
    throw Error("feature extraction: unsupported image type " + typeText(image) +
                " (1, 3 or 4 channels are supported)");
  cv::Mat depth8;
  switch (image.depth()) {
    case CV_8U:
      depth8 = image;
      break;
    case CV_16U:
      image.convertTo(depth8, CV_8U, 1.0 / 257.0);
      break;
    case CV_32F:
    case CV_64F:
      image.convertTo(depth8, CV_8U, 255.0);  // [0, 1] -> [0, 255], saturating; NaN -> 0
      break;
    default:
      throw Error("feature extraction: unsupported image type " + typeText(image) +
                  " (8-bit, 16-bit unsigned, float or double images are supported)");
  }
  if (ch == 1) return depth8;
  cv::Mat gray;
  cv::cvtColor(depth8, gray, ch == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  return gray;
}

// ---------------------------------------------------------------- factory

const std::vector<std::string>& featureExtractorNames() {
  static const std::vector<std::string> names = {"surf", "usurf", "sift", "orb", "akaze"};
  return names;
}

std::unique_ptr<FeatureExtractor> makeFeatureExtractor(const std::string& name,
                                                       const ParamSet& p) {
  if (name == "surf" || name == "usurf") {
    SurfOptions o = SurfOptions::fromParams(p);
    o.surf_upright = (name == "usurf");
    return std::make_unique<SurfExtractor>(o);
  }
  const int cap = FeaturesOptions::fromParams(p).features_max_keypoints;
  if (name == "sift" || name == "orb" || name == "akaze")
    return detail::makeOpenCvExtractor(name, cap);
  std::string list;
  for (const auto& n : featureExtractorNames()) list += (list.empty() ? "" : "|") + n;
  throw Error("unknown feature extractor '" + name + "' (valid: " + list + ")");
}

std::unique_ptr<FeatureExtractor> makeFeatureExtractor(const std::string& name) {
  return makeFeatureExtractor(name, ParamSet());
}

std::unique_ptr<FeatureExtractor> makeFeatureExtractor(const ParamSet& p) {
  return makeFeatureExtractor(FeaturesOptions::fromParams(p).features_detector, p);
}

// ---------------------------------------------------------------- I/O

namespace {

// OpenCV's format flag for a file name: XML for .xml, JSON for .json, YAML otherwise.
int storageFormat(const std::string& path) {
  auto ends = [&](const char* x) {
    const std::string e(x);
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  if (ends(".xml") || ends(".xml.gz")) return cv::FileStorage::FORMAT_XML;
  if (ends(".json") || ends(".json.gz")) return cv::FileStorage::FORMAT_JSON;
  return cv::FileStorage::FORMAT_YAML;
}

}  // namespace

void writeFeatures(const std::string& path, const FeatureSet& f) {
  // Written in memory, read back, then to the file atomically: a full disk or a text OpenCV
  // cannot parse is an Error, never a truncated file.
  std::string text;
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::MEMORY | storageFormat(path));
    if (!fs.isOpened()) throw Error(path + ": cannot write features");
    fs << "extractor" << f.extractor;
    fs << "image_width" << f.imageSize.width;
    fs << "image_height" << f.imageSize.height;
    fs << "norm" << (f.normType == cv::NORM_HAMMING ? "HAMMING" : "L2");
    fs << "total_ms" << f.timing.total_ms;
    cv::write(fs, "keypoints", f.keypoints);
    fs << "descriptors" << f.descriptors;
    text = fs.releaseAndGetString();
    cv::FileStorage check(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    std::vector<cv::KeyPoint> kp;
    cv::read(check["keypoints"], kp);
    if (kp.size() != f.keypoints.size())
      throw Error(path + ": the features text does not read back (" + std::to_string(kp.size()) +
                  " of " + std::to_string(f.keypoints.size()) + " keypoints)");
  } catch (const cv::Exception& e) {
    throw Error(path + ": cannot write features: " + e.what());
  }
  writeFileAtomic(path, text);
}

FeatureSet readFeatures(const std::string& path) {
  FeatureSet f;
  if (!std::ifstream(path)) throw Error(path + ": cannot open features file");
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) throw Error(path + ": cannot open features file");
    if (fs["keypoints"].empty() && fs["descriptors"].empty())
      throw Error(path + ": not a features file (no 'keypoints' or 'descriptors' node)");
    fs["extractor"] >> f.extractor;
    int w = 0, h = 0;
    fs["image_width"] >> w;
    fs["image_height"] >> h;
    f.imageSize = cv::Size(w, h);
    std::string norm;
    fs["norm"] >> norm;
    f.normType = norm == "HAMMING" ? cv::NORM_HAMMING : cv::NORM_L2;
    fs["total_ms"] >> f.timing.total_ms;
    cv::read(fs["keypoints"], f.keypoints);
    fs["descriptors"] >> f.descriptors;
  } catch (const cv::Exception& e) {
    throw Error(path + ": cannot read features: " + e.what());
  }
  if (!f.descriptors.empty() && f.descriptors.rows != static_cast<int>(f.keypoints.size()))
    throw Error(path + ": " + std::to_string(f.keypoints.size()) + " keypoints but " +
                std::to_string(f.descriptors.rows) + " descriptor rows");
  return f;
}

}  // namespace monoscope
