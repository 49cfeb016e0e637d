// Matcher evaluation on image pairs with a known homography: see match_eval.h.
#include "monoscope/match_eval.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <Eigen/Dense>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "monoscope/error.h"
#include "monoscope/features.h"
#include "monoscope/rng.h"

namespace monoscope {

Eigen::Matrix3d readHomographyMatrix(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw Error(path + ": cannot open homography file");
  Eigen::Matrix3d H;
  int count = 0;
  std::string line;
  long lineNo = 0;
  while (std::getline(f, line)) {
    ++lineNo;
    std::istringstream is(line);
    std::string tok;
    while (is >> tok) {
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (*end != '\0' || !std::isfinite(v))
        throw Error(fileLineMessage(path, lineNo, "'" + tok + "' is not a finite number"));
      if (count >= 9)
        throw Error(fileLineMessage(path, lineNo, "more than 9 numbers in a 3x3 homography"));
      H(count / 3, count % 3) = v;
      ++count;
    }
  }
  if (count != 9)
    throw Error(fileLineMessage(path, lineNo, "a 3x3 homography needs 9 numbers, found " +
                                                  std::to_string(count)));
  if (std::fabs(H.determinant()) < 1e-12)
    throw Error(path + ": the homography is singular");
  return H;
}

Eigen::Vector2d applyHomography(const Eigen::Matrix3d& H, const Eigen::Vector2d& x) {
  const Eigen::Vector3d p = H * Eigen::Vector3d(x.x(), x.y(), 1.0);
  if (p.z() == 0.0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan};
  }
  return {p.x() / p.z(), p.y() / p.z()};
}

MatchScore scoreMatches(const MatchResult& r, const std::vector<Eigen::Vector2d>& landmark_px,
                        const std::vector<Eigen::Vector2d>& feature_px, const Eigen::Matrix3d& H,
                        double tolerance_px) {
  if (landmark_px.size() != static_cast<std::size_t>(r.landmarks))
    throw Error("scoreMatches: positions do not match the result's size");
  std::vector<Eigen::Vector2d> mapped(landmark_px.size());
  for (std::size_t i = 0; i < landmark_px.size(); ++i) mapped[i] = applyHomography(H, landmark_px[i]);
  return scoreMatchesAt(r, mapped, feature_px, tolerance_px);
}

MatchScore scoreMatchesAt(const MatchResult& r, const std::vector<Eigen::Vector2d>& true_px,
                          const std::vector<Eigen::Vector2d>& feature_px, double tolerance_px) {
  if (true_px.size() != static_cast<std::size_t>(r.landmarks) ||
      feature_px.size() != static_cast<std::size_t>(r.features))
    throw Error("scoreMatches: positions do not match the result's size");
  const double tol2 = tolerance_px * tolerance_px;
  auto isTrue = [&](int i, int j) {
    const Eigen::Vector2d& t = true_px[static_cast<std::size_t>(i)];
    return t.allFinite() && (t - feature_px[static_cast<std::size_t>(j)]).squaredNorm() < tol2;
  };
  MatchScore s;
  for (int i = 0; i < r.landmarks; ++i)
    for (int j = 0; j < r.features; ++j)
      if (isTrue(i, j)) {
        ++s.possible;
        break;
      }
  s.returned = static_cast<int>(r.matches.size());
  for (const Match& mt : r.matches)
    if (isTrue(mt.landmark, mt.feature)) ++s.correct;
  s.precision = s.returned > 0 ? static_cast<double>(s.correct) / s.returned : 0.0;
  s.recall = s.possible > 0 ? static_cast<double>(s.correct) / s.possible : 0.0;
  return s;
}

namespace {

// Keeps the strongest keypoint of each exact location (ties: the first), in order.
void keepOnePerLocation(ImageFeatures* fp) {
  ImageFeatures& f = *fp;
  if (f.keypoints.empty()) return;
  std::map<std::pair<float, float>, int> best;  // location -> keypoint index
  for (int k = 0; k < static_cast<int>(f.keypoints.size()); ++k) {
    const auto& kp = f.keypoints[static_cast<std::size_t>(k)];
    auto [it, fresh] = best.emplace(std::make_pair(kp.pt.x, kp.pt.y), k);
    if (!fresh && kp.response > f.keypoints[static_cast<std::size_t>(it->second)].response) it->second = k;
  }
  std::vector<int> keep;
  for (int k = 0; k < static_cast<int>(f.keypoints.size()); ++k) {
    const auto& kp = f.keypoints[static_cast<std::size_t>(k)];
    if (best[std::make_pair(kp.pt.x, kp.pt.y)] == k) keep.push_back(k);
  }
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc(static_cast<int>(keep.size()), f.descriptors.cols, CV_32F);
  for (std::size_t r = 0; r < keep.size(); ++r) {
    kps.push_back(f.keypoints[static_cast<std::size_t>(keep[r])]);
    f.descriptors.row(keep[r]).copyTo(desc.row(static_cast<int>(r)));
  }
  f.keypoints.swap(kps);
  f.descriptors = desc;
}

}  // namespace

ImageFeatures extractSiftFeatures(const std::string& path, int max_features,
                                  bool one_per_location) {
  const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw Error(path + ": cannot read image");
  return extractImageFeatures(img, "sift", max_features, ParamSet(), one_per_location);
}

ImageFeatures extractImageFeatures(const std::string& path, const std::string& extractor,
                                   int max_features, const ParamSet& p, bool one_per_location) {
  const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw Error(path + ": cannot read image");
  return extractImageFeatures(img, extractor, max_features, p, one_per_location);
}

ImageFeatures extractImageFeatures(const cv::Mat& grey, const std::string& extractor,
                                   int max_features, const ParamSet& p, bool one_per_location) {
  if (grey.empty() || grey.type() != CV_8UC1)
    throw Error("extractImageFeatures: expected a non-empty 8-bit grey image");
  if (max_features < 1) throw Error("extractImageFeatures: max_features must be >= 1");
  ImageFeatures f;
  f.image_size = grey.size();
  if (extractor == "sift") {
    f.extractor = "opencv-sift";
    cv::Ptr<cv::SIFT> sift = cv::SIFT::create(max_features);
    sift->detectAndCompute(grey, cv::noArray(), f.keypoints, f.descriptors);
    if (f.descriptors.empty()) f.descriptors = cv::Mat(0, 128, CV_32F);
    if (f.descriptors.type() != CV_32F) f.descriptors.convertTo(f.descriptors, CV_32F);
  } else if (extractor == "surf" || extractor == "usurf") {
    ParamSet q = p;
    q.setOrThrow("surf_max_keypoints", static_cast<double>(max_features));
    const auto ex = makeFeatureExtractor(extractor, q);
    FeatureSet fs = ex->extract(grey);
    f.extractor = extractor;
    f.keypoints = std::move(fs.keypoints);
    f.descriptors =
        fs.descriptors.empty() ? cv::Mat(0, ex->descriptorSize(), CV_32F) : fs.descriptors;
  } else {
    throw Error("extractor '" + extractor +
                "': the matchers need L2 descriptors: sift, surf or usurf");
  }
  if (one_per_location) keepOnePerLocation(&f);
  return f;
}

PairInput makePairInput(const ImageFeatures& a, const ImageFeatures& b, const Eigen::Matrix3d& H,
                        const PairEvalOptions& o) {
  if (!(o.sigma_px > 0.0) || !std::isfinite(o.sigma_px))
    throw Error("pair evaluation: sigma_px must be > 0");
  if (!(o.meas_sigma_px >= 0.0) || !std::isfinite(o.meas_sigma_px))
    throw Error("pair evaluation: meas_sigma_px must be >= 0");
  PairInput p;
  Rng rng(o.seed);
  const double var = o.sigma_px * o.sigma_px + o.meas_sigma_px * o.meas_sigma_px;
  const Eigen::Matrix2d S = var * Eigen::Matrix2d::Identity();
  std::vector<int> rows;
  for (std::size_t k = 0; k < a.keypoints.size(); ++k) {
    const Eigen::Vector2d x(a.keypoints[k].pt.x, a.keypoints[k].pt.y);
    const Eigen::Vector2d hx = applyHomography(H, x);
    // Draw for every keypoint, so the noise of keypoint k does not depend on the others.
    const double nx = rng.gaussian(o.sigma_px), ny = rng.gaussian(o.sigma_px);
    if (!hx.allFinite()) continue;
    const Eigen::Vector2d z = hx + Eigen::Vector2d(nx, ny);
    if (z.x() < 0.0 || z.y() < 0.0 || z.x() >= b.image_size.width || z.y() >= b.image_size.height)
      continue;
    p.landmark_index.push_back(static_cast<int>(k));
    p.landmark_px.push_back(x);
    p.input.predicted_px.push_back(z);
    p.input.innovation_cov_px2.push_back(S);
    rows.push_back(static_cast<int>(k));
  }
  p.input.landmark_desc = cv::Mat(static_cast<int>(rows.size()), a.descriptors.cols, CV_32F);
  for (std::size_t r = 0; r < rows.size(); ++r)
    a.descriptors.row(rows[r]).copyTo(p.input.landmark_desc.row(static_cast<int>(r)));
  p.input.feature_desc = b.descriptors.clone();
  for (const auto& kp : b.keypoints) p.input.feature_px.emplace_back(kp.pt.x, kp.pt.y);
  // Laplacian signs: SURF stores them in class_id (+1 / -1); other extractors leave it -1
  // or 0 with no such meaning, so signs are used only when the extractor says so.
  auto isSurf = [](const std::string& e) { return e == "surf" || e == "usurf"; };
  const bool haveSigns = isSurf(a.extractor) && isSurf(b.extractor);
  if (haveSigns) {
    for (int k : rows) p.input.landmark_sign.push_back(a.keypoints[static_cast<std::size_t>(k)].class_id);
    for (const auto& kp : b.keypoints) p.input.feature_sign.push_back(kp.class_id);
  }
  return p;
}

}  // namespace monoscope
