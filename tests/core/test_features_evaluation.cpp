// Repeatability and matching score (Mikolajczyk et al. 2005 protocol): known answers on
// synthetic cases, the homography readers, and our SURF against OpenCV-contrib's figures.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "monoscope/error.h"
#include "monoscope/feature_evaluation.h"
#include "monoscope/features.h"
#include "test_support.h"

using namespace monoscope;

namespace {

double discIntersection(double r0, double r1, double c) {
  if (r0 + r1 <= c) return 0.0;
  const double rmin = std::min(r0, r1), rmax = std::max(r0, r1);
  if (c + rmin <= rmax) return CV_PI * rmin * rmin;
  const double a0 = 2.0 * std::acos((r0 * r0 + c * c - r1 * r1) / (2.0 * r0 * c));
  const double a1 = 2.0 * std::acos((r1 * r1 + c * c - r0 * r0) / (2.0 * r1 * c));
  return 0.5 * r0 * r0 * (a0 - std::sin(a0)) + 0.5 * r1 * r1 * (a1 - std::sin(a1));
}
double discOverlapError(double r0, double r1, double c) {
  const double in = discIntersection(r0, r1, c);
  return 1.0 - in / (CV_PI * (r0 * r0 + r1 * r1) - in);
}
cv::Matx22d disc(double r) { return cv::Matx22d::eye() * (1.0 / (r * r)); }

FeatureSet gridFeatures(cv::Size sz, cv::Point2f shift) {
  FeatureSet f;
  f.imageSize = sz;
  f.extractor = "test";
  int n = 0;
  for (int y = 30; y < sz.height - 30; y += 20)
    for (int x = 30; x < sz.width - 30; x += 20) {
      f.keypoints.emplace_back(static_cast<float>(x) + shift.x, static_cast<float>(y) + shift.y, 12.0f);
      ++n;
    }
  f.descriptors = cv::Mat(n, 8, CV_32F);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 8; ++c) f.descriptors.at<float>(i, c) = static_cast<float>(std::sin(0.37 * i * (c + 1)));
  return f;
}

TEST(OverlapError, MatchesTheAnalyticDiscOverlap) {
  HomographyEvalOptions o;
  o.overlapGridSteps = 200;
  // Same radius, offsets (not scaled by the normalisation to 30 px).
  for (double r : {3.0, 10.0, 40.0})
    for (double d : {0.0, 1.0, 4.0, 12.0}) {
      const double e = regionOverlapError({100, 100}, disc(r), {100 + d, 100}, disc(r), o);
      EXPECT_NEAR(e, discOverlapError(30, 30, d), 0.01) << "r " << r << " d " << d;
    }
  // Scale ratio only: 1.25 is inside the 40% limit, 1.3 outside.
  EXPECT_NEAR(regionOverlapError({0, 0}, disc(8), {0, 0}, disc(10), o), 1 - 1 / 1.5625, 0.01);
  EXPECT_LT(regionOverlapError({0, 0}, disc(8), {0, 0}, disc(10)), 0.4);
  EXPECT_GT(regionOverlapError({0, 0}, disc(10), {0, 0}, disc(13)), 0.4);
  EXPECT_EQ(regionOverlapError({0, 0}, disc(5), {200, 0}, disc(5)), 1.0);
  // An ellipse against the disc of the same area.
  const cv::Matx22d ell(1.0 / (20 * 20), 0, 0, 1.0 / (5 * 5));
  EXPECT_GT(regionOverlapError({0, 0}, disc(10), {0, 0}, ell), 0.4);
}

TEST(HomographyEvaluation, IdentityAndTranslationGiveFullScores) {
  const cv::Size sz(400, 300);
  const FeatureSet f = gridFeatures(sz, {0, 0});
  const HomographyEvaluation e = evaluateHomographyPair(f, f, cv::Matx33d::eye());
  EXPECT_EQ(e.keypoints1, static_cast<int>(f.keypoints.size()));
  EXPECT_EQ(e.common1, e.keypoints1);
  EXPECT_EQ(e.correspondences, e.common1);
  EXPECT_DOUBLE_EQ(e.repeatability, 1.0);
  EXPECT_DOUBLE_EQ(e.matchingScore, 1.0);
  // Image 2 is image 1 moved by (60, 45): keypoints near the edges leave the common part.
  const FeatureSet g = gridFeatures(sz, {60, 45});
  const cv::Matx33d T(1, 0, 60, 0, 1, 45, 0, 0, 1);
  const HomographyEvaluation t = evaluateHomographyPair(f, g, T);
  EXPECT_LT(t.common1, t.keypoints1);
  EXPECT_LT(t.common2, t.keypoints2);
  EXPECT_EQ(t.correspondences, std::min(t.common1, t.common2));
  EXPECT_DOUBLE_EQ(t.repeatability, 1.0);
  EXPECT_DOUBLE_EQ(t.matchingScore, 1.0);
  // Moved 4 px more than H says: the matches land more than 3 px away, but the regions still
  // correspond, because the protocol scales regions to radius 30 px and not the offset of
  // their centres (a 4 px offset of two 30 px discs is an overlap error of 0.14). 15 px more
  // (error 0.48) breaks the correspondences too.
  const HomographyEvaluation m = evaluateHomographyPair(f, gridFeatures(sz, {64, 45}), T);
  EXPECT_EQ(m.correctMatches, 0);
  EXPECT_DOUBLE_EQ(m.repeatability, 1.0);
  FeatureSet one, other;
  one.imageSize = other.imageSize = sz;
  one.keypoints = {cv::KeyPoint(150.f, 120.f, 12.f)};
  other.keypoints = {cv::KeyPoint(150.f + 60.f + 15.f, 120.f + 45.f, 12.f)};
  EXPECT_EQ(evaluateHomographyPair(one, other, T).correspondences, 0);
  other.keypoints[0].pt.x -= 10.f;  // 5 px: error 0.18
  EXPECT_EQ(evaluateHomographyPair(one, other, T).correspondences, 1);
  EXPECT_THROW(evaluateHomographyPair(f, f, cv::Matx33d::zeros()), Error);
}

TEST(HomographyReader, OxfordTextOpenCvXmlAndErrors) {
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/graf/H1to3p");
  const cv::Matx33d H = readHomography(test::sharedDataDir() + "/oxford/graf/H1to3p");
  EXPECT_NEAR(H(2, 2), 1.0, 1e-9);
  const std::string xml = "/usr/share/doc/opencv-doc/examples/data/H1to3p.xml";
  if (std::ifstream(xml).good()) {
    const cv::Matx33d X = readHomography(xml);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(X.val[i], H.val[i], 1e-6 * (1 + std::fabs(H.val[i])));
  }
  const std::string dir = test::tempDir("homography");
  std::ofstream(dir + "/bad") << "1 0 0\n0 x 0\n0 0 1\n";
  try {
    readHomography(dir + "/bad");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad:2:"), std::string::npos) << e.what();
  }
  std::ofstream(dir + "/short") << "1 0 0\n0 1 0\n";
  EXPECT_THROW(readHomography(dir + "/short"), Error);
  std::ofstream(dir + "/singular") << "1 0 0\n1 0 0\n0 0 1\n";
  EXPECT_THROW(readHomography(dir + "/singular"), Error);
  EXPECT_THROW(readHomography(dir + "/missing"), Error);
}

// Our SURF (hessian 400, as the reference) against OpenCV-contrib's SURF on the pairs of
// /work/shared/notes/reference-figures.md, evaluated with the same protocol.
TEST(SurfOnOxford, AtLeastOpenCvContribFigures) {
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/bikes/img4.ppm");
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/graf/img2.ppm");
  struct Ref {
    const char* seq;
    int k;
    double repeatability, matchingScore;
  };
  const Ref refs[] = {{"bikes", 2, 0.876, 0.821}, {"graf", 2, 0.642, 0.428}};
  SurfOptions o;
  o.surf_hessian_threshold = 400;
  const SurfExtractor surf(o);
  for (const Ref& r : refs) {
    const std::string dir = test::sharedDataDir() + "/oxford/" + r.seq;
    const cv::Mat a = cv::imread(dir + "/img1.ppm"), b = cv::imread(dir + "/img" + std::to_string(r.k) + ".ppm");
    ASSERT_FALSE(a.empty());
    ASSERT_FALSE(b.empty());
    const HomographyEvaluation e = evaluateHomographyPair(
        surf.extract(a), surf.extract(b), readHomography(dir + "/H1to" + std::to_string(r.k) + "p"));
    std::printf("%s 1-%d: repeatability %.3f (OpenCV-contrib %.3f), matching score %.3f (%.3f)\n",
                r.seq, r.k, e.repeatability, r.repeatability, e.matchingScore, r.matchingScore);
    EXPECT_GE(e.repeatability, r.repeatability - 0.02) << r.seq;
    EXPECT_GE(e.matchingScore, r.matchingScore - 0.02) << r.seq;
  }
}

}  // namespace
