// Repeatability and matching score on image pairs related by a homography (see the header).
#include "monoscope/feature_evaluation.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <opencv2/features2d.hpp>

#include "monoscope/error.h"

namespace monoscope {

namespace {

struct Region {
  int index = -1;       // into the keypoint list
  cv::Point2d centre;   // in image 1
  cv::Matx22d M;        // x'Mx <= 1 about the centre, in image 1
  double radius = 0.0;  // sqrt of the semi-axes product (a disc's radius)
};

bool mapPoint(const cv::Matx33d& H, cv::Point2d p, cv::Point2d* q) {
  const double z = H(2, 0) * p.x + H(2, 1) * p.y + H(2, 2);
  if (!(z > 1e-12)) return false;  // at or behind the line at infinity
  q->x = (H(0, 0) * p.x + H(0, 1) * p.y + H(0, 2)) / z;
  q->y = (H(1, 0) * p.x + H(1, 1) * p.y + H(1, 2)) / z;
  return std::isfinite(q->x) && std::isfinite(q->y);
}

// Jacobian of p -> H(p).
cv::Matx22d jacobian(const cv::Matx33d& H, cv::Point2d p) {
  const double h1 = H(0, 0) * p.x + H(0, 1) * p.y + H(0, 2);
  const double h2 = H(1, 0) * p.x + H(1, 1) * p.y + H(1, 2);
  const double h3 = H(2, 0) * p.x + H(2, 1) * p.y + H(2, 2);
  const double i3 = 1.0 / h3, i33 = i3 * i3;
  return {H(0, 0) * i3 - h1 * H(2, 0) * i33, H(0, 1) * i3 - h1 * H(2, 1) * i33,
          H(1, 0) * i3 - h2 * H(2, 0) * i33, H(1, 1) * i3 - h2 * H(2, 1) * i33};
}

// Half sizes of the axis-aligned bounding box of x'Mx <= 1.
cv::Point2d halfBox(const cv::Matx22d& M) {
  const double det = M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0);
  return {std::sqrt(M(1, 1) / det), std::sqrt(M(0, 0) / det)};
}

bool boxInside(cv::Point2d c, cv::Point2d hb, cv::Size sz) {
  return c.x - hb.x > 0.0 && c.x + hb.x < sz.width && c.y - hb.y > 0.0 &&
         c.y + hb.y < sz.height;
}

// The keypoints of `f` in the common part; their regions expressed in image 1 (`toImage1`
// is the identity for image 1 and H⁻¹ for image 2). `toOther` maps them into the other
// image for the visibility test.
std::vector<Region> commonRegions(const FeatureSet& f, cv::Size otherSize,
                                  const cv::Matx33d& toOther, const cv::Matx33d* toImage1) {
  std::vector<Region> out;
  for (std::size_t i = 0; i < f.keypoints.size(); ++i) {
    const cv::KeyPoint& k = f.keypoints[i];
    const double r = 0.5 * k.size;
    if (!(r > 0.0) || !std::isfinite(k.pt.x) || !std::isfinite(k.pt.y)) continue;
    const cv::Point2d c(k.pt.x, k.pt.y);
    if (!boxInside(c, {r, r}, f.imageSize)) continue;
    const cv::Matx22d M = cv::Matx22d::eye() * (1.0 / (r * r));
    cv::Point2d co;
    if (!mapPoint(toOther, c, &co)) continue;
    const cv::Matx22d Ai = jacobian(toOther, c).inv();
    const cv::Matx22d Mo = Ai.t() * M * Ai;
    if (!boxInside(co, halfBox(Mo), otherSize)) continue;
    Region reg;
    reg.index = static_cast<int>(i);
    if (!toImage1) {
      reg.centre = c;
      reg.M = M;
    } else {
      reg.centre = co;
      reg.M = Mo;
    }
    const double det = reg.M(0, 0) * reg.M(1, 1) - reg.M(0, 1) * reg.M(1, 0);
    reg.radius = std::pow(det, -0.25);
    out.push_back(reg);
  }
  return out;
}

bool isFiniteInvertible(const cv::Matx33d& H) {
  for (int i = 0; i < 9; ++i)
    if (!std::isfinite(H.val[i])) return false;
  return std::fabs(cv::determinant(H)) > 1e-12;
}

}  // namespace

double regionOverlapError(cv::Point2d c1, const cv::Matx22d& M1, cv::Point2d c2,
                          const cv::Matx22d& M2, const HomographyEvalOptions& o) {
  const double det1 = M1(0, 0) * M1(1, 1) - M1(0, 1) * M1(1, 0);
  const double det2 = M2(0, 0) * M2(1, 1) - M2(0, 1) * M2(1, 0);
  if (!(det1 > 0.0) || !(det2 > 0.0)) return 1.0;
  const double fac = o.normalisedRadius_px * std::pow(det1, 0.25);  // R / sqrt(axes product)
  const cv::Matx22d A = M1 * (1.0 / (fac * fac)), B = M2 * (1.0 / (fac * fac));
  const cv::Point2d d = c2 - c1;  // the offset is not scaled
  const cv::Point2d h1 = halfBox(A), h2 = halfBox(B);
  const double x0 = std::min(-h1.x, d.x - h2.x), x1 = std::max(h1.x, d.x + h2.x);
  const double y0 = std::min(-h1.y, d.y - h2.y), y1 = std::max(h1.y, d.y + h2.y);
  // Cheap rejection: disjoint bounding boxes.
  if (d.x - h2.x > h1.x || d.x + h2.x < -h1.x || d.y - h2.y > h1.y || d.y + h2.y < -h1.y)
    return 1.0;
  const double step = std::min(x1 - x0, y1 - y0) / std::max(4, o.overlapGridSteps);
  long inBoth = 0, inEither = 0;
  for (double y = y0 + 0.5 * step; y < y1; y += step) {
    const double yb = y - d.y;
    for (double x = x0 + 0.5 * step; x < x1; x += step) {
      const double xb = x - d.x;
      const bool a = A(0, 0) * x * x + 2.0 * A(0, 1) * x * y + A(1, 1) * y * y < 1.0;
      const bool b = B(0, 0) * xb * xb + 2.0 * B(0, 1) * xb * yb + B(1, 1) * yb * yb < 1.0;
      inBoth += (a && b);
      inEither += (a || b);
    }
  }
  if (inEither == 0 || inBoth == 0) return 1.0;
  return 1.0 - static_cast<double>(inBoth) / static_cast<double>(inEither);
}

HomographyEvaluation evaluateHomographyPair(const FeatureSet& f1, const FeatureSet& f2,
                                            const cv::Matx33d& H12,
                                            const HomographyEvalOptions& o) {
  if (!isFiniteInvertible(H12)) throw Error("homography evaluation: H is singular or not finite");
  if (f1.imageSize.area() <= 0 || f2.imageSize.area() <= 0)
    throw Error("homography evaluation: both feature sets need their image size");
  const cv::Matx33d H21 = H12.inv();
  HomographyEvaluation ev;
  ev.keypoints1 = static_cast<int>(f1.keypoints.size());
  ev.keypoints2 = static_cast<int>(f2.keypoints.size());
  const std::vector<Region> r1 = commonRegions(f1, f2.imageSize, H12, nullptr);
  const std::vector<Region> r2 = commonRegions(f2, f1.imageSize, H21, &H21);
  ev.common1 = static_cast<int>(r1.size());
  ev.common2 = static_cast<int>(r2.size());
  const int minCommon = std::min(ev.common1, ev.common2);
  if (minCommon == 0) return ev;

  // Region correspondences. r2 sorted by x in image 1 for the neighbourhood search.
  std::vector<int> order(r2.size());
  for (std::size_t i = 0; i < r2.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return r2[static_cast<std::size_t>(a)].centre.x < r2[static_cast<std::size_t>(b)].centre.x;
  });
  std::vector<double> xs(order.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    xs[i] = r2[static_cast<std::size_t>(order[i])].centre.x;
  struct Pair {
    double overlap;
    int i1, i2;
  };
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < r1.size(); ++i) {
    const Region& a = r1[i];
    const double reach = 4.0 * a.radius;
    auto lo = std::lower_bound(xs.begin(), xs.end(), a.centre.x - reach);
    auto hi = std::upper_bound(xs.begin(), xs.end(), a.centre.x + reach);
    for (auto it = lo; it != hi; ++it) {
      const int j = order[static_cast<std::size_t>(it - xs.begin())];
      const Region& b = r2[static_cast<std::size_t>(j)];
      const cv::Point2d d = b.centre - a.centre;
      if (std::hypot(d.x, d.y) >= reach) continue;
      const double err = regionOverlapError(a.centre, a.M, b.centre, b.M, o);
      if (err < o.maxOverlapError) pairs.push_back({1.0 - err, static_cast<int>(i), j});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    if (a.overlap != b.overlap) return a.overlap > b.overlap;
    if (a.i1 != b.i1) return a.i1 < b.i1;
    return a.i2 < b.i2;
  });
  std::vector<char> used1(r1.size(), 0), used2(r2.size(), 0);
  for (const Pair& p : pairs) {
    if (used1[static_cast<std::size_t>(p.i1)] || used2[static_cast<std::size_t>(p.i2)]) continue;
    used1[static_cast<std::size_t>(p.i1)] = used2[static_cast<std::size_t>(p.i2)] = 1;
    ++ev.correspondences;
  }
  ev.repeatability = static_cast<double>(ev.correspondences) / minCommon;

  // Matching score.
  if (f1.descriptors.empty() || f2.descriptors.empty()) return ev;
  if (f1.descriptors.type() != f2.descriptors.type() ||
      f1.descriptors.cols != f2.descriptors.cols ||
      f1.descriptors.rows != ev.keypoints1 || f2.descriptors.rows != ev.keypoints2)
    throw Error("homography evaluation: the two descriptor sets differ in type or size, or "
                "do not match their keypoints");
  cv::Mat d1(static_cast<int>(r1.size()), f1.descriptors.cols, f1.descriptors.type());
  cv::Mat d2(static_cast<int>(r2.size()), f2.descriptors.cols, f2.descriptors.type());
  for (std::size_t i = 0; i < r1.size(); ++i)
    f1.descriptors.row(r1[i].index).copyTo(d1.row(static_cast<int>(i)));
  for (std::size_t i = 0; i < r2.size(); ++i)
    f2.descriptors.row(r2[i].index).copyTo(d2.row(static_cast<int>(i)));
  const int norm = f1.descriptors.depth() == CV_8U ? cv::NORM_HAMMING : cv::NORM_L2;
  std::vector<cv::DMatch> matches;
  cv::BFMatcher(norm).match(d1, d2, matches);
  for (const cv::DMatch& m : matches) {
    const cv::KeyPoint& k1 = f1.keypoints[static_cast<std::size_t>(r1[static_cast<std::size_t>(m.queryIdx)].index)];
    const cv::KeyPoint& k2 = f2.keypoints[static_cast<std::size_t>(r2[static_cast<std::size_t>(m.trainIdx)].index)];
    cv::Point2d q;
    if (!mapPoint(H12, cv::Point2d(k1.pt.x, k1.pt.y), &q)) continue;
    if (std::hypot(q.x - k2.pt.x, q.y - k2.pt.y) < o.maxMatchDistance_px) ++ev.correctMatches;
  }
  ev.matchingScore = static_cast<double>(ev.correctMatches) / minCommon;
  return ev;
}

cv::Matx33d readHomography(const std::string& path) {
  auto endsWith = [&](const char* ext) {
    const std::string e(ext);
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  if (endsWith(".xml") || endsWith(".yml") || endsWith(".yaml") || endsWith(".json")) {
    if (!std::ifstream(path)) throw Error(path + ": cannot open");
    try {
      cv::FileStorage fs(path, cv::FileStorage::READ);
      if (!fs.isOpened()) throw Error(path + ": cannot open");
      for (cv::FileNodeIterator it = fs.root().begin(); it != fs.root().end(); ++it) {
        cv::Mat m;
        (*it) >> m;
        if (m.rows == 3 && m.cols == 3 && m.channels() == 1) {
          cv::Matx33d H;
          cv::Mat(m).convertTo(cv::Mat(3, 3, CV_64F, H.val), CV_64F);
          if (!isFiniteInvertible(H)) throw Error(path + ": the homography is singular");
          return H;
        }
      }
    } catch (const cv::Exception& e) {
      throw Error(path + ": cannot read a homography: " + e.what());
    }
    throw Error(path + ": no 3x3 matrix in this file");
  }
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open");
  cv::Matx33d H;
  int n = 0;
  long lineNo = 0;
  std::string line;
  while (std::getline(in, line)) {
    ++lineNo;
    std::istringstream ls(line);
    std::string tok;
    while (ls >> tok) {
      if (n == 9) throw Error(fileLineMessage(path, lineNo, "more than nine numbers"));
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0' || !std::isfinite(v))
        throw Error(fileLineMessage(path, lineNo, "not a number: '" + tok + "'"));
      H.val[n++] = v;
    }
  }
  if (n != 9)
    throw Error(fileLineMessage(path, lineNo, "expected nine numbers (a 3x3 homography), found " +
                                                  std::to_string(n)));
  if (!isFiniteInvertible(H)) throw Error(path + ": the homography is singular");
  return H;
}

}  // namespace monoscope
