// The analysis views on fixed synthetic models: screenshot baselines with a tolerance, and
// their interactions (click a cost cell, hover a feature, timeline keys, histogram updates).
#include <cmath>

#include <QApplication>
#include <QKeyEvent>
#include <QSignalSpy>
#include <QTest>
#include <gtest/gtest.h>

#include "image_compare.h"
#include "monoscope/rng.h"
#include "monoscope_widgets/assignment_view.h"
#include "monoscope_widgets/chart_views.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/map_view.h"
#include "monoscope_widgets/timeline.h"

using namespace monoscope;
using namespace monoscope::widgets;

namespace {

constexpr double kTolerance = 0.0005;

template <class W>
void showFixed(W& w, int width, int height) {
  w.resize(width, height);
  w.setAttribute(Qt::WA_DontShowOnScreen);
  w.show();
  for (int i = 0; i < 5; ++i) QApplication::processEvents(QEventLoop::AllEvents, 10);
}

ParticleHistogramModel particleModel(double spread, double x0 = 1.0) {
  ParticleHistogramModel m;
  Rng rng(42);
  for (int i = 0; i < 2000; ++i) {
    m.particles.emplace_back(x0 + spread * rng.gaussian(), 2.0 + 0.5 * spread * rng.gaussian(),
                             wrapTwoPi(0.3 + 0.2 * rng.gaussian()));
    m.weights.push_back(0.5 + rng.uniform());
  }
  for (int k = 0; k < 100; ++k) m.neff_fraction.push_back(0.5 + 0.4 * std::cos(0.1 * k));
  m.current_frame = 99;
  m.has_truth = true;
  m.truth = Pose2(1.05, 2.0, 0.3);
  return m;
}

ImageViewModel imageModel() {
  ImageViewModel m;
  m.image = QImage(320, 240, QImage::Format_RGB32);
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      const int g = ((x / 20 + y / 20) % 2) ? 90 : 150;
      m.image.setPixel(x, y, qRgb(g, g, g + 10));
    }
  for (int i = 0; i < 6; ++i) {
    ImageFeature f;
    f.x = 40 + 45 * i;
    f.y = 60 + 20 * (i % 3);
    f.size = 12 + 3 * i;
    f.angle_deg = i % 2 ? -1 : 30.0 * i;
    f.sign = i % 2 ? 1 : -1;
    m.features.push_back(f);
    ImagePrediction p;
    p.x = f.x + 6;
    p.y = f.y + 30;
    p.cov << 30, 8, 8, 20;
    p.landmark_id = 100 + i;
    m.predictions.push_back(p);
  }
  m.outcome = {FeatureOutcome::Matched, FeatureOutcome::Matched, FeatureOutcome::NewCandidate,
               FeatureOutcome::Unmatched, FeatureOutcome::GatedOut, FeatureOutcome::Matched};
  m.matched_prediction = {0, 1, -1, -1, -1, 5};
  m.best_gated_prediction = {-1, -1, -1, -1, 4, -1};
  m.cost.assign(6, std::vector<double>(6, 5.0));
  for (int i = 0; i < 6; ++i) m.cost[std::size_t(i)][std::size_t(i)] = 1.0 + 0.1 * i;
  m.cost[4][4] = INFINITY;
  m.comparison = {{0, 0}, {1, 2}, {3, 3}};
  m.comparison_name = "nn";
  m.caption = "frame 7";
  return m;
}

}  // namespace

TEST(Views, ParticleHistogramMatchesBaselineAndFollowsTheParticles) {
  ParticleHistogramView v;
  showFixed(v, 640, 480);
  v.setModel(particleModel(0.2));
  const QImage a = v.grabView();
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(a, "particle_histograms", kTolerance, &msg)) << msg.toStdString();
  v.setModel(particleModel(0.05, 1.1));  // narrower and shifted: the truth marker moves
  const QImage b = v.grabView();
  EXPECT_GT(test::compareImages(b, a).fractionDifferent, 4 * kTolerance);
}

TEST(Views, WeightedHistogramNormalisesAndHonoursWeights) {
  const auto h = weightedHistogram({0.1, 0.2, 0.9, 5.0}, {1, 1, 2, 0}, 0, 1, 2);
  ASSERT_EQ(h.size(), 2u);
  EXPECT_DOUBLE_EQ(h[0], 0.5);
  EXPECT_DOUBLE_EQ(h[1], 0.5);  // the zero-weight sample at 5.0 is ignored
}

TEST(Views, DepthHistogramMatchesBaseline) {
  DepthHistogramView v;
  showFixed(v, 560, 320);
  DepthHistogramModel m;
  m.title = "candidate 3";
  for (int i = 0; i < 100; ++i) {
    const double d = 0.5 + 4.5 * i / 99.0;
    m.depths_m.push_back(d);
    m.weights.push_back(std::exp(-0.5 * std::pow((d - 2.2) / 0.4, 2)));
    m.pruned.push_back(d > 4.0);
  }
  v.setModel(m);
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(v.grabView(), "depth_histogram", kTolerance, &msg)) << msg.toStdString();
}

TEST(Views, SeriesViewMatchesBaseline) {
  SeriesView v;
  showFixed(v, 560, 320);
  SeriesModel m;
  m.title = "odometry correction";
  m.x_label = "t [s]";
  m.y_label = "turn scale";
  Series s{"s", {}, {}, 30, 80, 200};
  for (int i = 0; i < 60; ++i) {
    s.t.push_back(i * 0.5);
    s.v.push_back(1.0 - 0.036 * (1 - std::exp(-i / 10.0)));
  }
  m.series.push_back(s);
  m.has_cursor = true;
  m.cursor_t = 20;
  v.setModel(m);
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(v.grabView(), "series", kTolerance, &msg)) << msg.toStdString();
}

TEST(Views, MapViewMatchesBaselineIn2dAnd3d) {
  MapView v;
  showFixed(v, 560, 420);
  MapModel m;
  Rng rng(42);
  for (int i = 0; i < 300; ++i)
    m.particles.emplace_back(2 + 0.2 * rng.gaussian(), 1 + 0.2 * rng.gaussian(), wrapTwoPi(0.4 + 0.1 * rng.gaussian()));
  for (int i = 0; i < 5; ++i) {
    MapLandmark l;
    l.position = Eigen::Vector3d(-1 + i, 3 - 0.3 * i, 0.5 + 0.2 * i);
    l.covariance = Eigen::Vector3d(0.02 * (i + 1), 0.01, 0.01).asDiagonal();
    l.covariance(0, 1) = l.covariance(1, 0) = 0.004;
    l.id = i;
    l.matched = i == 2;
    m.landmarks.push_back(l);
  }
  MapTrajectory gt{"ground truth", {}, 30, 160, 60}, est{"estimate", {}, 200, 40, 40};
  for (int k = 0; k <= 40; ++k) {
    gt.poses.emplace_back(2 * std::cos(k * 0.05) , 1 + std::sin(k * 0.05), 0);
    est.poses.emplace_back(2 * std::cos(k * 0.05) + 0.05, 1 + std::sin(k * 0.05) - 0.03, 0);
  }
  m.trajectories = {gt, est};
  m.has_estimate = true;
  m.estimate = Pose2(2, 1, 0.4);
  v.setModel(m);
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(v.grabView(), "map_2d", kTolerance, &msg)) << msg.toStdString();
  v.set3d(true);
  EXPECT_TRUE(test::matchesBaseline(v.grabView(), "map_3d", kTolerance, &msg)) << msg.toStdString();
}

TEST(Views, ImageViewMatchesBaselineWithAndWithoutComparison) {
  ImageView v;
  showFixed(v, 480, 360);
  v.setModel(imageModel());
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(v.grab().toImage(), "image_view", kTolerance, &msg)) << msg.toStdString();
  v.setShowComparison(true);
  EXPECT_TRUE(test::matchesBaseline(v.grab().toImage(), "image_view_nn", kTolerance, &msg)) << msg.toStdString();
}

TEST(Views, ImageViewExplainsAFeaturesCostRow) {
  ImageView v;
  showFixed(v, 480, 360);
  v.setModel(imageModel());
  const QString m0 = v.explainFeature(0);
  EXPECT_TRUE(m0.contains("matched to landmark 100")) << m0.toStdString();
  EXPECT_TRUE(m0.contains("<- chosen")) << m0.toStdString();
  const QString m4 = v.explainFeature(4);
  EXPECT_TRUE(m4.contains("gated out")) << m4.toStdString();
  EXPECT_TRUE(m4.contains("forbidden")) << m4.toStdString();
  EXPECT_TRUE(v.explainFeature(2).contains("starts a candidate"));
  // Clicking on a feature selects it.
  QSignalSpy spy(&v, &ImageView::featureSelected);
  const auto& f = v.model().features[3];
  const double s = std::min(480 / 320.0, 360 / 240.0);
  QTest::mouseClick(&v, Qt::LeftButton, {}, QPoint(int(0.5 * (480 - s * 320) + s * f.x), int(0.5 * (360 - s * 240) + s * f.y)));
  ASSERT_EQ(spy.count(), 1);
  EXPECT_EQ(spy.at(0).at(0).toInt(), 3);
  EXPECT_EQ(v.selectedFeature(), 3);
}

TEST(Views, AssignmentViewCellClickAndBaseline) {
  AssignmentView v;
  showFixed(v, 400, 300);
  AssignmentViewModel m;
  const auto im = imageModel();
  m.cost = im.cost;
  m.row_to_col = {0, 1, -1, -1, -1, 5};
  m.row_ids = {100, 101, 102, 103, 104, 105};
  v.setModel(m);
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(v.grab().toImage(), "assignment_view", kTolerance, &msg)) << msg.toStdString();
  QSignalSpy spy(&v, &AssignmentView::cellClicked);
  // The centre of cell (row 2, col 4).
  const double gx = 40, gy = 24, gw = 400 - 50, gh = 300 - 34;
  QTest::mouseClick(&v, Qt::LeftButton, {}, QPoint(int(gx + 4.5 * gw / 6), int(gy + 2.5 * gh / 6)));
  ASSERT_EQ(spy.count(), 1);
  EXPECT_EQ(spy.at(0).at(0).toInt(), 2);
  EXPECT_EQ(spy.at(0).at(1).toInt(), 4);
}

TEST(Views, TimelineKeysAndPlayRequestFramesInOrder) {
  Timeline t;
  showFixed(t, 900, 40);
  std::vector<double> times;
  for (int i = 0; i < 50; ++i) times.push_back(1000 + 0.01 * i);
  t.setFrames(times);
  std::vector<long> requested;
  QObject::connect(&t, &Timeline::seekRequested, [&](long k) {
    requested.push_back(k);
    t.setCurrent(k);  // the owner shows the frame, then reports it
  });
  t.setCurrent(10);
  QTest::keyClick(&t, Qt::Key_Right);
  QTest::keyClick(&t, Qt::Key_Left);
  QTest::keyClick(&t, Qt::Key_End);
  QTest::keyClick(&t, Qt::Key_Home);
  QTest::keyClick(&t, Qt::Key_PageDown);
  EXPECT_EQ(requested, (std::vector<long>{11, 10, 49, 0, 10}));
  requested.clear();
  t.setPlaying(true);
  EXPECT_TRUE(QTest::qWaitFor([&] { return !t.playing(); }, 5000));
  ASSERT_FALSE(requested.empty());
  // At 1x the frames come in order; a display slower than the log skips to the frame due and
  // counts the ones it dropped.
  for (std::size_t i = 0; i < requested.size(); ++i) EXPECT_GT(requested[i], i ? requested[i - 1] : 10L);
  EXPECT_EQ(static_cast<long>(requested.size()) + t.droppedFrames(), 39);
  EXPECT_EQ(t.current(), 49);
  // As fast as possible: every frame, in order.
  t.setCurrent(10);
  t.setSpeed(0.0);
  requested.clear();
  t.setPlaying(true);
  EXPECT_TRUE(QTest::qWaitFor([&] { return !t.playing(); }, 5000));
  ASSERT_EQ(requested.size(), 39u);
  for (std::size_t i = 0; i < requested.size(); ++i) EXPECT_EQ(requested[i], 11 + long(i));
  EXPECT_EQ(t.droppedFrames(), 0);
}
