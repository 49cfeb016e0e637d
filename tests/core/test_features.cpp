// Feature extractors: SURF's detector, orientation and descriptor on synthetic images with a
// known answer; bad input; thread independence; the OpenCV adapters; FileStorage I/O.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../../core/src/features/surf_internal.h"
#include "monoscope/error.h"
#include "monoscope/features.h"
#include "monoscope/rng.h"
#include "test_support.h"

using namespace monoscope;

namespace {

// A mid-grey image with Gaussian blobs (std sigma_px); dark blobs when amplitude < 0.
struct Blob {
  double x, y, sigma, amplitude;
};
cv::Mat blobImage(cv::Size sz, const std::vector<Blob>& blobs, double base = 128.0) {
  cv::Mat f(sz, CV_64F, cv::Scalar(base));
  for (const Blob& b : blobs) {
    const int r = static_cast<int>(std::ceil(4 * b.sigma));
    for (int y = std::max(0, static_cast<int>(b.y) - r); y <= std::min(sz.height - 1, static_cast<int>(b.y) + r); ++y)
      for (int x = std::max(0, static_cast<int>(b.x) - r); x <= std::min(sz.width - 1, static_cast<int>(b.x) + r); ++x) {
        const double d2 = (x - b.x) * (x - b.x) + (y - b.y) * (y - b.y);
        f.at<double>(y, x) += b.amplitude * std::exp(-d2 / (2 * b.sigma * b.sigma));
      }
  }
  cv::Mat u8;
  f.convertTo(u8, CV_8U);
  return u8;
}

// Deterministic texture: smoothed uniform noise from monoscope::Rng.
cv::Mat noiseImage(cv::Size sz, std::uint64_t seed, double blur = 1.5) {
  Rng rng(seed);
  cv::Mat f(sz, CV_32F);
  for (int y = 0; y < sz.height; ++y)
    for (int x = 0; x < sz.width; ++x) f.at<float>(y, x) = static_cast<float>(rng.uniform() * 255.0);
  cv::GaussianBlur(f, f, cv::Size(), blur);
  cv::Mat u8;
  cv::normalize(f, f, 0, 255, cv::NORM_MINMAX);
  f.convertTo(u8, CV_8U);
  return u8;
}

const cv::KeyPoint* nearest(const std::vector<cv::KeyPoint>& kps, cv::Point2f p) {
  const cv::KeyPoint* best = nullptr;
  double bd = 1e300;
  for (const auto& k : kps) {
    const double d = std::hypot(k.pt.x - p.x, k.pt.y - p.y);
    if (d < bd) {
      bd = d;
      best = &k;
    }
  }
  return best;
}

void expectSameFeatures(const FeatureSet& a, const FeatureSet& b) {
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
    EXPECT_EQ(a.keypoints[i].pt, b.keypoints[i].pt);
    EXPECT_EQ(a.keypoints[i].size, b.keypoints[i].size);
    EXPECT_EQ(a.keypoints[i].angle, b.keypoints[i].angle);
    EXPECT_EQ(a.keypoints[i].response, b.keypoints[i].response);
    EXPECT_EQ(a.keypoints[i].class_id, b.keypoints[i].class_id);
  }
  ASSERT_EQ(a.descriptors.size(), b.descriptors.size());
  if (!a.descriptors.empty()) {
    EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_INF), 0.0);
  }
}

void expectFiniteUnitDescriptors(const FeatureSet& f) {
  for (int r = 0; r < f.descriptors.rows; ++r) {
    const float* d = f.descriptors.ptr<float>(r);
    double n2 = 0;
    for (int c = 0; c < f.descriptors.cols; ++c) {
      ASSERT_TRUE(std::isfinite(d[c])) << "row " << r << " col " << c;
      n2 += static_cast<double>(d[c]) * d[c];
    }
    // Unit length, or all zero for a flat window.
    if (n2 > 0) {
      EXPECT_NEAR(n2, 1.0, 1e-4) << "row " << r;
    }
  }
}

// ---------------------------------------------------------------- parameters, factory

TEST(Features, FactoryNamesAndOptions) {
  for (const std::string& n : featureExtractorNames()) {
    const auto e = makeFeatureExtractor(n);
    EXPECT_EQ(e->name(), n);
  }
  EXPECT_EQ(makeFeatureExtractor("surf")->descriptorSize(), 64);
  EXPECT_EQ(makeFeatureExtractor("sift")->descriptorSize(), 128);
  EXPECT_EQ(makeFeatureExtractor("orb")->normType(), cv::NORM_HAMMING);
  try {
    makeFeatureExtractor("brisk");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("surf|usurf|sift|orb|akaze"), std::string::npos);
  }
  ParamSet p;
  p.setOrThrow("surf_extended", "true");
  p.setOrThrow("surf_upright", "true");
  const auto s = makeFeatureExtractor("surf", p);  // "surf" means the rotating one
  EXPECT_EQ(s->name(), "surf");
  EXPECT_EQ(s->descriptorSize(), 128);
  p.setOrThrow("features_detector", "usurf");
  EXPECT_EQ(makeFeatureExtractor(p)->name(), "usurf");
  SurfOptions bad;
  bad.surf_octaves = 0;
  try {
    SurfExtractor x(bad);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("surf_octaves"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------- the vectorised kernel

TEST(SurfKernel, VectorisedRowEqualsScalarFilters) {
  const cv::Mat img = noiseImage({157, 121}, 7, 0.8);
  surf_detail::Integral I;
  surf_detail::computeIntegral(img, &I);
  for (int L : {9, 15, 27, 51}) {
    surf_detail::LayerGeom g;
    g.L = L;
    g.lobe = L / 3;
    g.invArea = 1.0f / static_cast<float>(L * L);
    for (int step : {1, 2, 3, 4}) {
      const int h = g.half();
      const int y = h + 3;
      const int c0 = (h + step - 1) / step;
      const int cMax = (img.cols - 1 - h) / step;
      for (int n : {1, 5, 8, 13, cMax - c0 + 1}) {
        if (c0 + n - 1 > cMax || n <= 0) continue;
        std::vector<float> out(static_cast<std::size_t>(n), -1.f);
        surf_detail::hessianRow(I, g, y, step, c0, n, out.data());
        for (int j = 0; j < n; ++j)
          EXPECT_EQ(out[static_cast<std::size_t>(j)],
                    surf_detail::hessianDetScalar(I, g, (c0 + j) * step, y))
              << "L " << L << " step " << step << " n " << n << " j " << j;
      }
    }
  }
}

TEST(SurfKernel, IntegralBoxSumsStayExactWhenTheIntegralWraps) {
  // 4200 x 4200 white: the integral reaches 4.5e9 > 2^32, box sums must still be exact.
  cv::Mat img(4200, 4200, CV_8U, cv::Scalar(255));
  surf_detail::Integral I;
  surf_detail::computeIntegral(img, &I);
  EXPECT_EQ(I.box(4100, 4100, 4200, 4200), 255 * 100 * 100);
  EXPECT_EQ(I.box(0, 0, 100, 100), 255 * 100 * 100);
  EXPECT_EQ(I.box(10, 4000, 3000, 4010), 255 * 2990 * 10);
}

// ---------------------------------------------------------------- detector

TEST(SurfDetector, FindsBlobsWithPositionScaleAndLaplacianSign) {
  // Gaussian blobs of std sigma. With true Gaussian derivatives the scale-normalised
  // determinant of the Hessian peaks at s = sigma (size 7.5 sigma); the box filters peak
  // lower, at size 5.4 sigma (the same for OpenCV-contrib's layout). What matters is that
  // size is proportional to sigma: the three blobs must agree within 10%.
  const std::vector<Blob> blobs = {{60.3, 70.6, 3.0, -90}, {160.0, 64.0, 5.0, 90},
                                   {100.7, 170.2, 8.0, -90}};
  const cv::Mat img = blobImage({240, 240}, blobs);
  SurfOptions o;
  o.surf_hessian_threshold = 50;
  const FeatureSet f = SurfExtractor(o).extract(img);
  ASSERT_GE(f.keypoints.size(), 3u);
  std::vector<double> ratios;
  for (const Blob& b : blobs) {
    const cv::KeyPoint* k = nearest(f.keypoints, cv::Point2f(static_cast<float>(b.x), static_cast<float>(b.y)));
    ASSERT_NE(k, nullptr);
    EXPECT_LT(std::hypot(k->pt.x - b.x, k->pt.y - b.y), 0.35) << "blob at " << b.x << "," << b.y;
    ratios.push_back(k->size / b.sigma);
    EXPECT_NEAR(k->size / b.sigma, 5.4, 0.8) << "blob sigma " << b.sigma;
    EXPECT_EQ(k->class_id, b.amplitude < 0 ? 1 : -1) << "dark blob: trace > 0";
    EXPECT_GT(k->response, 50.0f);
  }
  EXPECT_NEAR(ratios[1] / ratios[0], 1.0, 0.1);
  EXPECT_NEAR(ratios[2] / ratios[0], 1.0, 0.1);
  // Strongest first.
  for (std::size_t i = 1; i < f.keypoints.size(); ++i)
    EXPECT_GE(f.keypoints[i - 1].response, f.keypoints[i].response);
}

TEST(SurfDetector, NothingOnAFlatImageOrBelowTheThreshold) {
  const cv::Mat flat(200, 300, CV_8U, cv::Scalar(77));
  EXPECT_TRUE(SurfExtractor().extract(flat).keypoints.empty());
  const cv::Mat img = blobImage({120, 120}, {{60, 60, 4.0, -60}});
  SurfOptions o;
  o.surf_hessian_threshold = 1e8;
  EXPECT_TRUE(SurfExtractor(o).extract(img).keypoints.empty());
}

TEST(SurfDetector, CapKeepsTheStrongestAndMaskFilters) {
  const cv::Mat img = noiseImage({320, 240}, 11);
  SurfOptions o;
  o.surf_hessian_threshold = 100;
  const FeatureSet all = SurfExtractor(o).extract(img);
  ASSERT_GT(all.keypoints.size(), 60u);
  o.surf_max_keypoints = 50;
  const FeatureSet capped = SurfExtractor(o).extract(img);
  ASSERT_EQ(capped.keypoints.size(), 50u);
  ASSERT_EQ(capped.descriptors.rows, 50);
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(capped.keypoints[static_cast<std::size_t>(i)].pt, all.keypoints[static_cast<std::size_t>(i)].pt);
    EXPECT_EQ(cv::norm(capped.descriptors.row(i), all.descriptors.row(i), cv::NORM_INF), 0.0);
  }
  cv::Mat mask(img.size(), CV_8U, cv::Scalar(0));
  mask(cv::Rect(0, 0, 160, 240)).setTo(255);
  const FeatureSet left = SurfExtractor().extract(img, mask);
  for (const auto& k : left.keypoints) EXPECT_LT(k.pt.x, 160.5f);
  EXPECT_THROW(SurfExtractor().extract(img, cv::Mat(10, 10, CV_8U)), Error);
}

TEST(SurfDetector, ResultsDoNotDependOnTheThreadCount) {
  const cv::Mat img = noiseImage({400, 300}, 3);
  SurfOptions o;
  o.surf_hessian_threshold = 100;
  const int before = cv::getNumThreads();
  cv::setNumThreads(1);
  const FeatureSet one = SurfExtractor(o).extract(img);
  cv::setNumThreads(2);
  const FeatureSet two = SurfExtractor(o).extract(img);
  cv::setNumThreads(before);
  ASSERT_GT(one.keypoints.size(), 100u);
  expectSameFeatures(one, two);
  expectSameFeatures(one, SurfExtractor(o).extract(img));
}

TEST(SurfDetector, ConcurrentAndNestedCallsGiveTheSameResults) {
  // One const extractor used from the tasks of an outer parallel_for_ (each call runs its
  // own parallel_for_ inside, so TBB may start another outer task on a waiting thread).
  std::vector<cv::Mat> imgs;
  for (int i = 0; i < 6; ++i) imgs.push_back(noiseImage({260 + 20 * i, 200}, 100 + static_cast<std::uint64_t>(i)));
  SurfOptions o;
  o.surf_hessian_threshold = 150;
  const SurfExtractor surf(o);
  std::vector<FeatureSet> seq, par(imgs.size());
  for (const cv::Mat& m : imgs) seq.push_back(surf.extract(m));
  cv::parallel_for_(cv::Range(0, static_cast<int>(imgs.size())), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i)
      par[static_cast<std::size_t>(i)] = surf.extract(imgs[static_cast<std::size_t>(i)]);
  });
  for (std::size_t i = 0; i < imgs.size(); ++i) {
    SCOPED_TRACE(i);
    expectSameFeatures(seq[i], par[i]);
  }
}

TEST(SurfDetector, InitialStepAndOctavesChangeTheLayout) {
  const cv::Mat img = noiseImage({320, 240}, 5);
  SurfOptions o;
  o.surf_hessian_threshold = 100;
  const FeatureSet base = SurfExtractor(o).extract(img);
  o.surf_init_step = 2;
  const FeatureSet coarse = SurfExtractor(o).extract(img);
  EXPECT_LT(coarse.keypoints.size(), base.keypoints.size());
  o.surf_init_step = 1;
  o.surf_octaves = 1;
  const FeatureSet oneOctave = SurfExtractor(o).extract(img);
  for (const auto& k : oneOctave.keypoints) {
    EXPECT_EQ(k.octave, 0);
    EXPECT_LT(k.size, 27.0f + 6.0f);  // the top detection layer of octave 0 is 27 (+1 layer)
  }
}

// ---------------------------------------------------------------- orientation, descriptor

TEST(SurfDescriptor, QuarterTurnsRotateTheAngleAndKeepTheDescriptor) {
  // cv::rotate permutes pixels exactly: every angle must turn by 90° and the descriptor of
  // the same point must stay (nearly) the same; U-SURF's must not.
  const cv::Mat img = noiseImage({201, 201}, 21, 2.0);
  cv::Mat rot;
  cv::rotate(img, rot, cv::ROTATE_90_CLOCKWISE);  // (x, y) -> (H-1-y, x): angle + 90°
  SurfOptions o;
  o.surf_hessian_threshold = 200;
  o.surf_octaves = 1;  // step 1 everywhere, so the sampling grid maps onto itself
  const SurfExtractor surf(o);
  const FeatureSet a = surf.extract(img);
  ASSERT_GT(a.keypoints.size(), 20u);
  std::vector<cv::KeyPoint> mapped = a.keypoints;
  for (auto& k : mapped) k.pt = cv::Point2f(static_cast<float>(img.rows - 1) - k.pt.y, k.pt.x);
  const FeatureSet b = surf.describe(rot, mapped);
  ASSERT_EQ(b.keypoints.size(), a.keypoints.size());
  int angleOk = 0, descOk = 0;
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
    double d = std::fabs(std::fmod(a.keypoints[i].angle + 90.0, 360.0) - b.keypoints[i].angle);
    d = std::min(d, 360 - d);
    angleOk += d < 1.0;
    descOk += cv::norm(a.descriptors.row(static_cast<int>(i)), b.descriptors.row(static_cast<int>(i))) < 0.15;
  }
  EXPECT_GE(angleOk, static_cast<int>(0.95 * a.keypoints.size()));
  EXPECT_GE(descOk, static_cast<int>(0.9 * a.keypoints.size()));
  // Detection itself is covariant too.
  const FeatureSet c = surf.extract(rot);
  EXPECT_EQ(c.keypoints.size(), a.keypoints.size());

  o.surf_upright = true;
  const SurfExtractor usurf(o);
  const FeatureSet ua = usurf.extract(img), ub = usurf.describe(rot, mapped);
  int uSame = 0;
  for (std::size_t i = 0; i < ua.keypoints.size(); ++i) {
    EXPECT_EQ(ua.keypoints[i].angle, 0.0f);
    uSame += cv::norm(ua.descriptors.row(static_cast<int>(i)), ub.descriptors.row(static_cast<int>(i))) < 0.15;
  }
  EXPECT_LT(uSame, static_cast<int>(0.3 * ua.keypoints.size()));
}

TEST(SurfDescriptor, ExtendedAndUprightShapesAndUnitLength) {
  const cv::Mat img = noiseImage({300, 220}, 9);
  for (bool ext : {false, true})
    for (bool up : {false, true}) {
      SurfOptions o;
      o.surf_extended = ext;
      o.surf_upright = up;
      o.surf_hessian_threshold = 200;
      const FeatureSet f = SurfExtractor(o).extract(img);
      ASSERT_GT(f.keypoints.size(), 10u);
      EXPECT_EQ(f.descriptors.cols, ext ? 128 : 64);
      EXPECT_EQ(f.descriptors.type(), CV_32F);
      EXPECT_EQ(f.descriptors.rows, static_cast<int>(f.keypoints.size()));
      EXPECT_EQ(f.normType, cv::NORM_L2);
      EXPECT_EQ(f.extractor, up ? "usurf" : "surf");
      expectFiniteUnitDescriptors(f);
      for (const auto& k : f.keypoints) {
        EXPECT_TRUE(k.class_id == 1 || k.class_id == -1);
        EXPECT_GE(k.angle, 0.0f);
        EXPECT_LT(k.angle, 360.0f);
      }
    }
}

TEST(SurfDescriptor, DescribeDropsOnlyInvalidKeypointsAndNeverReadsOutside) {
  // Keypoints on the very border, in the corners, huge and tiny: the Haar boxes that leave the
  // image contribute zero and nothing is read outside the integral image (run under ASan).
  const cv::Mat img = noiseImage({64, 48}, 13);
  std::vector<cv::KeyPoint> kps = {
      {0.0f, 0.0f, 9.0f},     {63.0f, 47.0f, 9.0f},  {63.0f, 0.0f, 300.0f},
      {0.0f, 47.0f, 6000.0f}, {31.5f, 23.5f, 0.5f},  {31.5f, 23.5f, 2000.0f},
      {-1.0f, 5.0f, 9.0f},    {64.5f, 5.0f, 9.0f},   {10.0f, 10.0f, 0.0f},
      {10.0f, 10.0f, 7000.0f}, {NAN, 3.0f, 9.0f},   {3.0f, INFINITY, 9.0f}};
  for (bool up : {false, true})
    for (bool ext : {false, true}) {
      SurfOptions o;
      o.surf_upright = up;
      o.surf_extended = ext;
      const FeatureSet f = SurfExtractor(o).describe(img, kps);
      ASSERT_EQ(f.keypoints.size(), 6u);  // the last six are outside, empty or oversized
      ASSERT_EQ(f.descriptors.rows, 6);
      expectFiniteUnitDescriptors(f);
    }
  EXPECT_TRUE(SurfExtractor().describe(img, {}).keypoints.empty());
}

// ---------------------------------------------------------------- bad input

TEST(SurfInput, EmptyImageIsAClearError) {
  try {
    SurfExtractor().extract(cv::Mat());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos);
  }
  EXPECT_THROW(makeFeatureExtractor("orb")->extract(cv::Mat()), Error);
}

TEST(SurfInput, TinyImagesGiveNoKeypointsAndNoError) {
  for (cv::Size sz : {cv::Size(1, 1), cv::Size(2, 3), cv::Size(9, 9), cv::Size(11, 11),
                      cv::Size(12, 40), cv::Size(40, 12), cv::Size(20, 20), cv::Size(31, 29)}) {
    const cv::Mat img = noiseImage(sz, 17, 0.7);
    for (const std::string& n : featureExtractorNames()) {
      FeatureSet f;
      ASSERT_NO_THROW(f = makeFeatureExtractor(n)->extract(img)) << n << " " << sz;
      EXPECT_EQ(f.descriptors.rows, static_cast<int>(f.keypoints.size())) << n << " " << sz;
      for (const auto& k : f.keypoints) {
        EXPECT_GE(k.pt.x, 0.0f);
        EXPECT_LE(k.pt.x, static_cast<float>(sz.width - 1));
      }
    }
  }
}

TEST(SurfInput, ColourSixteenBitAndFloatImagesAreConverted) {
  const cv::Mat grey = noiseImage({200, 150}, 19);
  SurfOptions o;
  o.surf_hessian_threshold = 200;
  const SurfExtractor surf(o);
  const FeatureSet ref = surf.extract(grey);
  ASSERT_GT(ref.keypoints.size(), 10u);
  cv::Mat bgr, bgra, u16, f32, f64;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  cv::cvtColor(grey, bgra, cv::COLOR_GRAY2BGRA);
  grey.convertTo(u16, CV_16U, 257.0);
  grey.convertTo(f32, CV_32F, 1.0 / 255.0);
  grey.convertTo(f64, CV_64F, 1.0 / 255.0);
  for (const cv::Mat* m : {&bgr, &bgra, &u16, &f32, &f64}) {
    SCOPED_TRACE(m->type());
    expectSameFeatures(ref, surf.extract(*m));
  }
  // Float images outside [0, 1] saturate; NaN pixels become 0: no NaN reaches a descriptor.
  cv::Mat wild = f32.clone();
  wild.at<float>(50, 50) = NAN;
  wild.at<float>(60, 60) = 7.0f;
  wild.at<float>(70, 70) = -3.0f;
  expectFiniteUnitDescriptors(surf.extract(wild));
}

TEST(SurfInput, UnsupportedTypesAndHugeImagesAreClearErrors) {
  for (int type : {CV_8SC1, CV_16SC1, CV_32SC1, CV_8UC2}) {
    const cv::Mat m(20, 20, type, cv::Scalar(1));
    try {
      SurfExtractor().extract(m);
      FAIL() << "type " << type;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("unsupported image type"), std::string::npos);
    }
  }
  // A header only: more pixels than supported; refused before any pixel is read.
  std::uint8_t dummy = 0;
  const cv::Mat huge(20000, 20000, CV_8U, &dummy);
  try {
    SurfExtractor().extract(huge);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("20000x20000"), std::string::npos) << e.what();
  }
}

TEST(SurfInput, VeryLargeImageWithWrappingIntegral) {
  // 5000 x 5000 bright image: the integral wraps past 2^32 halfway down. The same blob at
  // the top-left and at the bottom-right must be found with the same response and (U-SURF:
  // a round blob has no defined orientation) the same descriptor, up to the float rounding
  // of coordinates near 5000.
  const int n = 5000;
  cv::Mat img(n, n, CV_8U, cv::Scalar(200));
  const cv::Mat blob = blobImage({41, 41}, {{20, 20, 3.0, -120}}, 200.0);
  blob.copyTo(img(cv::Rect(100, 100, 41, 41)));
  blob.copyTo(img(cv::Rect(n - 141, n - 141, 41, 41)));
  SurfOptions o;
  o.surf_upright = true;
  const FeatureSet f = SurfExtractor(o).extract(img);
  ASSERT_EQ(f.keypoints.size(), 2u);
  const cv::KeyPoint& a = f.keypoints[0].pt.x < 1000 ? f.keypoints[0] : f.keypoints[1];
  const cv::KeyPoint& b = f.keypoints[0].pt.x < 1000 ? f.keypoints[1] : f.keypoints[0];
  EXPECT_NEAR(a.pt.x, 120.0f, 0.1f);
  EXPECT_NEAR(b.pt.x, static_cast<float>(n - 121), 0.1f);
  EXPECT_EQ(a.response, b.response);
  EXPECT_EQ(a.size, b.size);
  EXPECT_LT(cv::norm(f.descriptors.row(0), f.descriptors.row(1), cv::NORM_INF), 1e-3);
}

// ---------------------------------------------------------------- OpenCV adapters

TEST(OpenCvExtractors, SameInterfaceSortedAndUnknownSign) {
  const cv::Mat img = noiseImage({320, 240}, 23);
  for (const char* n : {"sift", "orb", "akaze"}) {
    SCOPED_TRACE(n);
    const auto e = makeFeatureExtractor(n);
    const FeatureSet f = e->extract(img);
    ASSERT_GT(f.keypoints.size(), 10u);
    EXPECT_EQ(f.extractor, n);
    EXPECT_EQ(f.descriptors.rows, static_cast<int>(f.keypoints.size()));
    EXPECT_EQ(f.descriptors.cols, e->descriptorSize());
    EXPECT_EQ(f.descriptors.type(), e->descriptorType());
    EXPECT_EQ(f.normType, e->normType());
    for (std::size_t i = 0; i < f.keypoints.size(); ++i) {
      EXPECT_EQ(f.keypoints[i].class_id, 0);
      if (i) {
        EXPECT_GE(f.keypoints[i - 1].response, f.keypoints[i].response);
      }
    }
    const FeatureSet d = e->describe(img, f.keypoints);
    EXPECT_EQ(d.descriptors.rows, static_cast<int>(d.keypoints.size()));
    EXPECT_GT(d.keypoints.size(), f.keypoints.size() / 2);
  }
  ParamSet p;
  p.setOrThrow("features_max_keypoints", 25.0);
  for (const char* n : {"sift", "orb", "akaze"})
    EXPECT_LE(makeFeatureExtractor(n, p)->extract(img).keypoints.size(), 25u) << n;
}

// ---------------------------------------------------------------- I/O

TEST(FeatureIo, YamlRoundTripAndErrors) {
  const cv::Mat img = noiseImage({200, 160}, 29);
  SurfOptions o;
  o.surf_hessian_threshold = 200;
  const FeatureSet f = SurfExtractor(o).extract(img);
  ASSERT_GT(f.keypoints.size(), 5u);
  const std::string dir = test::tempDir("features_io");
  writeFeatures(dir + "/f.yml", f);
  const FeatureSet g = readFeatures(dir + "/f.yml");
  EXPECT_EQ(g.extractor, "surf");
  EXPECT_EQ(g.imageSize, f.imageSize);
  EXPECT_EQ(g.normType, cv::NORM_L2);
  ASSERT_EQ(g.keypoints.size(), f.keypoints.size());
  for (std::size_t i = 0; i < f.keypoints.size(); ++i) {
    EXPECT_FLOAT_EQ(g.keypoints[i].pt.x, f.keypoints[i].pt.x);
    EXPECT_EQ(g.keypoints[i].class_id, f.keypoints[i].class_id);
  }
  EXPECT_LT(cv::norm(g.descriptors, f.descriptors, cv::NORM_INF), 1e-6);
  // The nodes the issue asks for, read with plain OpenCV.
  cv::FileStorage fs(dir + "/f.yml", cv::FileStorage::READ);
  std::vector<cv::KeyPoint> kps;
  cv::read(fs["keypoints"], kps);
  cv::Mat desc;
  fs["descriptors"] >> desc;
  EXPECT_EQ(kps.size(), f.keypoints.size());
  EXPECT_EQ(desc.rows, f.descriptors.rows);
  // Errors name the file.
  try {
    writeFeatures(dir + "/no/such/dir/f.yml", f);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/dir"), std::string::npos);
  }
  EXPECT_THROW(readFeatures(dir + "/missing.yml"), Error);
  cv::FileStorage other(dir + "/other.yml", cv::FileStorage::WRITE);
  other << "something" << 3;
  other.release();
  EXPECT_THROW(readFeatures(dir + "/other.yml"), Error);
}

}  // namespace
