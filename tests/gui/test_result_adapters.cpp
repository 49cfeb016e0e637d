// The adapters from core's results to the views' models, on hand-built results: MCL's camera
// fields (keypoints, the matcher's input and result) -> the image and assignment views, with
// the main window's wiring between them; the odometry-correction and the islands metrics -> the
// series view.
#include <cmath>
#include <limits>

#include <QApplication>
#include <QTest>
#include <gtest/gtest.h>

#include "image_compare.h"
#include "main_window.h"
#include "monoscope/estimators.h"
#include "monoscope/matching.h"
#include "monoscope/slam.h"
#include "monoscope_widgets/assignment_view.h"
#include "monoscope_widgets/chart_views.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/map_view.h"
#include "result_adapters.h"
#include "test_support.h"

using namespace monoscope;
using monoscope::widgets::FeatureOutcome;

namespace {

constexpr int kLandmarks = 5, kFeatures = 7;

// 5 landmarks x 7 features, through the real matcher (default options: hungarian, gate 9.21,
// non-match cost 0.8). Landmark i is predicted at (60 + 100 i, 200) px with sigma 5 px; its
// descriptor is the unit vector e_i. Features:
//   0, 1, 2  on landmarks 0, 1, 2 with their descriptors            -> matched
//   3        3 px from landmark 3, descriptor e_7 (cost 1.43 > 0.8)  -> new candidate
//   4        on landmark 4 with its descriptor, opposite sign         -> gated out (sign), 4
//   5        at (100, 400): outside every gate, nearest landmark 0    -> gated out, 0
//   6        at (500, 50): outside every gate, nearest landmark 4     -> gated out, 4
// Only the cells (i, i), i < 4, are allowed: 31 of the 35 are forbidden.
std::shared_ptr<MclSessionResult> handBuiltCameraResult() {
  auto r = std::make_shared<MclSessionResult>();
  r->frame = 0;
  MatchInput in;
  in.landmark_desc = cv::Mat::zeros(kLandmarks, 8, CV_32F);
  in.feature_desc = cv::Mat::zeros(kFeatures, 8, CV_32F);
  for (int i = 0; i < kLandmarks; ++i) {
    in.landmark_desc.at<float>(i, i) = 1.0f;
    in.predicted_px.emplace_back(60 + 100 * i, 200);
    Eigen::Matrix2d S;
    S << 25, 0, 0, 25;
    in.innovation_cov_px2.push_back(S);
    in.landmark_sign.push_back(1);
    r->mcl.match_landmark_ids.push_back(10 + i);
  }
  const double fx[kFeatures] = {60, 160, 260, 363, 460, 100, 500};
  const double fy[kFeatures] = {200, 200, 200, 200, 200, 400, 50};
  const int fdesc[kFeatures] = {0, 1, 2, 7, 4, 5, 6};
  for (int j = 0; j < kFeatures; ++j) {
    in.feature_desc.at<float>(j, fdesc[j]) = 1.0f;
    in.feature_px.emplace_back(fx[j], fy[j]);
    in.feature_sign.push_back(j == 4 ? -1 : 1);
    cv::KeyPoint k(cv::Point2f(static_cast<float>(fx[j]), static_cast<float>(fy[j])),
                   static_cast<float>(12 + 2 * j), j % 2 ? -1.0f : 30.0f * j);
    k.class_id = in.feature_sign.back();
    r->mcl.keypoints.push_back(k);
  }
  r->mcl.match = matchFeatures(in, MatchOptions::fromParams(ParamSet()));
  in.landmark_desc = cv::Mat();  // the camera path keeps the input without descriptors
  in.feature_desc = cv::Mat();
  r->mcl.match_input = in;
  return r;
}

int countOutcome(const widgets::ImageViewModel& m, FeatureOutcome o) {
  return static_cast<int>(std::count(m.outcome.begin(), m.outcome.end(), o));
}

}  // namespace

TEST(ResultAdapters, CameraResultGivesFeaturesPredictionsAndOutcomeLines) {
  const auto r = handBuiltCameraResult();
  ASSERT_EQ(r->mcl.match.matches.size(), 3u) << "the matcher's result is not the one designed";
  widgets::ImageViewModel m;
  ASSERT_TRUE(gui::addMatchOverlay(r->mcl, &m));
  ASSERT_EQ(m.features.size(), 7u);
  ASSERT_EQ(m.predictions.size(), 5u);
  // Keypoints: scale circle (size) and orientation (angle; -1 = upright), sign from the input.
  EXPECT_DOUBLE_EQ(m.features[2].size, 16.0);
  EXPECT_DOUBLE_EQ(m.features[2].angle_deg, 60.0);
  EXPECT_DOUBLE_EQ(m.features[3].angle_deg, -1.0);
  EXPECT_EQ(m.features[4].sign, -1);
  // Predictions: position, ellipse from the innovation covariance, landmark id, matched flag.
  EXPECT_DOUBLE_EQ(m.predictions[3].x, 360.0);
  EXPECT_DOUBLE_EQ(m.predictions[3].cov(0, 0), 25.0);
  EXPECT_EQ(m.predictions[3].landmark_id, 13);
  EXPECT_TRUE(m.predictions[0].matched);
  EXPECT_FALSE(m.predictions[3].matched);
  EXPECT_FALSE(m.predictions[4].matched);
  // Outcomes: 3 matched lines, 1 new candidate, 3 gated-out lines, none without landmarks.
  EXPECT_EQ(countOutcome(m, FeatureOutcome::Matched), 3);
  EXPECT_EQ(countOutcome(m, FeatureOutcome::NewCandidate), 1);
  EXPECT_EQ(countOutcome(m, FeatureOutcome::GatedOut), 3);
  EXPECT_EQ(countOutcome(m, FeatureOutcome::Unmatched), 0);
  EXPECT_EQ(m.matched_prediction, (std::vector<int>{0, 1, 2, -1, -1, -1, -1}));
  EXPECT_EQ(m.best_gated_prediction, (std::vector<int>{-1, -1, -1, -1, 4, 0, 4}));
  // The cost rows behind hover / click.
  ASSERT_EQ(m.cost.size(), 5u);
  ASSERT_EQ(m.cost[0].size(), 7u);
  EXPECT_TRUE(std::isinf(m.cost[4][4]));  // sign mismatch
  EXPECT_NEAR(m.cost[3][3], std::sqrt(2.0) + 0.05 * 9.0 / 25.0, 1e-6);
  widgets::ImageView v;
  v.setModel(m);
  EXPECT_TRUE(v.explainFeature(1).contains("matched to landmark 11")) << v.explainFeature(1).toStdString();
  EXPECT_TRUE(v.explainFeature(3).contains("starts a candidate")) << v.explainFeature(3).toStdString();
  EXPECT_TRUE(v.explainFeature(4).contains("gated out")) << v.explainFeature(4).toStdString();
  EXPECT_TRUE(v.explainFeature(4).contains("landmark 14: forbidden")) << v.explainFeature(4).toStdString();
  // The nearest-neighbour comparison: landmark 4's nearest feature of its sign is not feature 4.
  EXPECT_EQ(m.comparison_name, "nn");
  ASSERT_EQ(m.comparison.size(), 5u);
  EXPECT_EQ(m.comparison[0], std::make_pair(0, 0));
  EXPECT_NE(m.comparison[4].first, 4);
  // The ratio test keeps only the unambiguous ones: landmarks 3 and 4 have no feature nearer
  // than the others (all at sqrt 2).
  widgets::ImageViewModel mr;
  ASSERT_TRUE(gui::addMatchOverlay(r->mcl, &mr, gui::Comparison{"ratio", 0.8}));
  EXPECT_EQ(mr.comparison_name, "ratio");
  EXPECT_EQ(mr.comparison, (std::vector<std::pair<int, int>>{{0, 0}, {1, 1}, {2, 2}}));
}

TEST(ResultAdapters, AssignmentModelIsTheGatedCostMatrixWithTheChosenPairs) {
  const auto r = handBuiltCameraResult();
  const auto a = gui::assignmentModel(*r);
  ASSERT_EQ(a.cost.size(), 5u);
  int forbidden = 0;
  for (int i = 0; i < kLandmarks; ++i) {
    ASSERT_EQ(a.cost[static_cast<std::size_t>(i)].size(), 7u);
    for (int j = 0; j < kFeatures; ++j) {
      const double c = a.cost[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      const bool allowed = r->mcl.match.gateAt(i, j) == GateStatus::Allowed;
      EXPECT_EQ(std::isinf(c), !allowed) << i << "," << j;
      if (allowed) {
        EXPECT_DOUBLE_EQ(c, r->mcl.match.cost(i, j));
      }
      forbidden += !allowed;
    }
  }
  EXPECT_EQ(forbidden, 31);
  EXPECT_EQ(r->mcl.match.gateAt(4, 4), GateStatus::SignMismatch);
  EXPECT_EQ(a.row_to_col, (std::vector<int>{0, 1, 2, -1, -1}));
  EXPECT_EQ(a.row_ids, (std::vector<int>{10, 11, 12, 13, 14}));
  EXPECT_DOUBLE_EQ(a.unmatched_cost, 0.4);
  // Results without camera data give empty models (and the image keeps its predictions).
  EXPECT_TRUE(gui::assignmentModel(MclSessionResult()).cost.empty());
  widgets::ImageViewModel m;
  EXPECT_FALSE(gui::addMatchOverlay(MclFrameResult(), &m));
}

TEST(ResultAdapters, AssignmentCellClickHighlightsThePairInTheImage) {
  // The main window's wiring, on a hand-built result shown over a small log's frame 0.
  MemoryDataset d;
  d.info_.name = "one";
  d.info_.format = "memory";
  for (int k = 0; k < 3; ++k) {
    Frame f;
    f.t = k;
    d.frames.push_back(f);
  }
  d.finalize();
  const std::string dir = test::tempDir("log");
  writeNativeLog(d, dir);
  gui::MainWindow w{ParamSet()};
  w.setHeadless(true);
  w.resize(1100, 720);
  w.setAttribute(Qt::WA_DontShowOnScreen);
  w.show();
  w.openPath(QString::fromStdString(dir));
  w.waitIdle();
  ASSERT_TRUE(w.dataset()) << w.lastError().toStdString();
  w.onResult(handBuiltCameraResult(), std::make_shared<std::vector<FrameSummary>>());
  auto* av = w.assignmentView();
  ASSERT_EQ(av->model().cost.size(), 5u);
  ASSERT_EQ(w.imageView()->model().features.size(), 7u);
  w.grabView("assignment");  // the tab is current and laid out
  av->setGatedOnly(false);  // feature 5 is gated out for every landmark: shown on request
  QPoint at(-1, -1);
  for (int y = 0; y < av->height() && at.x() < 0; y += 2)
    for (int x = 0; x < av->width(); x += 2)
      if (av->cellAt(QPoint(x, y)) == std::make_pair(2, 5)) {
        at = QPoint(x + 4, y + 4);
        break;
      }
  ASSERT_GE(at.x(), 0);
  ASSERT_EQ(av->cellAt(at), std::make_pair(2, 5));
  QTest::mouseClick(av, Qt::LeftButton, {}, at);
  EXPECT_EQ(w.imageView()->selectedFeature(), 5);
  // And the image view's selection names its cost row.
  EXPECT_TRUE(w.imageView()->explainFeature(5).contains("gated out"));
  // The adapted views, through the window (the demo's camera path has no matcher result yet).
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(w.grabView("assignment"), "adapted_assignment", 0.0005, &msg)) << msg.toStdString();
  EXPECT_TRUE(test::matchesBaseline(w.grabView("image"), "adapted_image", 0.0005, &msg)) << msg.toStdString();
  // View > Overlay the ratio-test matches: the window re-adapts the image with match_ratio.
  w.setComparison("ratio");
  EXPECT_TRUE(w.imageView()->showComparison());
  EXPECT_EQ(w.imageView()->model().comparison.size(), 3u);
  w.setComparison("nn");
  EXPECT_EQ(w.imageView()->model().comparison.size(), 5u);
  w.setComparison("");
  EXPECT_FALSE(w.imageView()->showComparison());
}

namespace {
// A 560 x 420 series view of `m` matches `baseline`; the view of `none` differs from it visibly
// and matches `noneBaseline` (when not empty).
void expectSeriesView(const widgets::SeriesModel& m, const QString& baseline,
                      const widgets::SeriesModel& none, const QString& noneBaseline) {
  widgets::SeriesView v;
  v.resize(560, 420);
  v.setAttribute(Qt::WA_DontShowOnScreen);
  v.show();
  for (int i = 0; i < 5; ++i) QApplication::processEvents(QEventLoop::AllEvents, 10);
  v.setModel(m);
  const QImage img = v.grabView();
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(img, baseline, 0.0005, &msg)) << msg.toStdString();
  v.setModel(none);
  const QImage message = v.grabView();
  EXPECT_GT(test::compareImages(message, img).fractionDifferent, 0.01);
  if (!noneBaseline.isEmpty()) {
    EXPECT_TRUE(test::matchesBaseline(message, noneBaseline, 0.0005, &msg)) << msg.toStdString();
  }
}

std::vector<FrameSummary> correctionTrack(int frames) {
  std::vector<FrameSummary> track;
  for (int k = 0; k < frames; ++k) {
    FrameSummary s;
    s.frame = static_cast<std::size_t>(k);
    s.time_s = 100.0 + 0.2 * k;
    const double e = 1 - std::exp(-k / 12.0);
    s.metrics = {{"neff_ratio", 0.5},
                 {"odo_turn_scale", 1.0 - 0.04 * e},
                 {"odo_drift_rad_per_m", 0.02 * e},
                 {"odo_objective", 3.0 * std::exp(-k / 8.0) + 0.2}};
    track.push_back(s);
  }
  return track;
}
}  // namespace

TEST(ResultAdapters, CorrectionSeriesFromTheMetricsAndItsBaseline) {
  const auto track = correctionTrack(60);
  const auto m = gui::correctionModel(track, 30);
  ASSERT_EQ(m.series.size(), 3u);
  EXPECT_EQ(m.series[0].panel, 0);
  EXPECT_EQ(m.series[2].panel, 2);
  ASSERT_EQ(m.series[1].t.size(), 60u);
  EXPECT_DOUBLE_EQ(m.series[1].t[10], 2.0);
  EXPECT_DOUBLE_EQ(m.series[1].v[10], 0.02 * (1 - std::exp(-10 / 12.0)));
  EXPECT_TRUE(m.has_cursor);
  EXPECT_DOUBLE_EQ(m.cursor_t, 6.0);
  // A run without odometry correction: no series, and the view says so.
  std::vector<FrameSummary> plain = track;
  for (auto& s : plain) s.metrics.resize(1);
  const auto none = gui::correctionModel(plain, 30);
  EXPECT_TRUE(none.series.empty());
  EXPECT_EQ(none.title, "no odometry correction in this run");
  expectSeriesView(m, "correction_view", none, "correction_view_none");
}

namespace {
// Four islands: island 0 leads until frame 19, island 2 from frame 20 on, island 3 falls far
// behind (below the floor); the best particle sits in the leader, except in island 1 at frames
// 30-34.
std::vector<FrameSummary> islandTrack(int frames) {
  std::vector<FrameSummary> track;
  for (int k = 0; k < frames; ++k) {
    FrameSummary s;
    s.frame = static_cast<std::size_t>(k);
    s.time_s = 1248444189.5 + 0.25 * k;
    const double e[4] = {-0.01 * k, -0.02 * k, k >= 20 ? 0.1 * (k - 20) - 0.19 : -0.03 * k,
                         -2.0 * k};
    const double lead = *std::max_element(e, e + 4);
    double second = -1e300;
    for (double x : e)
      if (x < lead) second = std::max(second, x);
    const int leader = static_cast<int>(std::max_element(e, e + 4) - e);
    const int best = k >= 30 && k < 35 ? 1 : leader;
    s.metrics = {{"neff_ratio", 0.5}, {"log_evidence", lead}};
    s.series = {{"best_island", -1, double(best)}};
    if (k > 0) s.series.push_back({"island_margin", -1, lead - second});
    for (int i = 0; i < 4; ++i) s.series.push_back({"island_bf", i, e[i] - lead});
    track.push_back(s);
  }
  return track;
}
}  // namespace

TEST(ResultAdapters, IslandSeriesFromTheTypedSeriesAndItsBaseline) {
  const auto track = islandTrack(60);
  const auto m = gui::islandModel(track, 32);
  // Four log Bayes factor series (panel 0), the best island (1), the margin (2).
  ASSERT_EQ(m.series.size(), 6u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(m.series[i].name, "island " + std::to_string(i));
    EXPECT_EQ(m.series[i].panel, 0);
    ASSERT_EQ(m.series[i].v.size(), 60u);
  }
  EXPECT_EQ(m.series[4].panel, 1);
  EXPECT_EQ(m.series[5].panel, 2);
  ASSERT_EQ(m.series[5].t.size(), 59u);  // no margin at frame 0 (all islands tie)
  EXPECT_DOUBLE_EQ(m.series[0].t[10], 2.5);
  // The leader is at 0; island 3 is drawn no lower than the floor.
  EXPECT_DOUBLE_EQ(m.series[2].v[40], 0.0);
  EXPECT_DOUBLE_EQ(m.series[0].v[10], 0.0);
  EXPECT_DOUBLE_EQ(m.series[1].v[10], -0.2 - (-0.1));
  EXPECT_DOUBLE_EQ(m.series[3].v[40], gui::kIslandFloorNats);
  // The best island as steps: island 0 until frame 20, then 2 (one extra point at each change:
  // 0 -> 2 at frame 20, 2 -> 1 at 30, 1 -> 2 at 35).
  const auto& best = m.series[4];
  ASSERT_EQ(best.v.size(), 63u);
  EXPECT_DOUBLE_EQ(best.t[20], best.t[21]);
  EXPECT_DOUBLE_EQ(best.v[20], 0.0);
  EXPECT_DOUBLE_EQ(best.v[21], 2.0);
  EXPECT_DOUBLE_EQ(best.t[31], best.t[32]);
  EXPECT_DOUBLE_EQ(best.v[31], 2.0);
  EXPECT_DOUBLE_EQ(best.v[34], 1.0);  // frame 32
  EXPECT_DOUBLE_EQ(best.v.back(), 2.0);
  EXPECT_TRUE(m.has_cursor);
  EXPECT_DOUBLE_EQ(m.cursor_t, 8.0);
  // Frame 32: island 2 (0.1 * 12 - 0.19 = 1.01) leads island 0 (-0.32) by 1.33 nats.
  EXPECT_EQ(m.title, "islands: best particle in 1, leader 2 by 1.3 nats");
  // Metric names are never parsed (old-style names are ignored); an island_bf value without
  // an island index is ignored too.
  std::vector<FrameSummary> odd = track;
  for (auto& s : odd) {
    s.metrics.push_back({"island_bf_7", -1.0});
    s.series.push_back({"island_bf", -1, 0.0});
  }
  EXPECT_EQ(gui::islandModel(odd, 32).series.size(), 6u);
  EXPECT_EQ(gui::islandModel(odd, 32).title, m.title);
  // A run without islands: no series, and the view says so.
  std::vector<FrameSummary> plain = track;
  for (auto& s : plain) s.series.clear();
  const auto none = gui::islandModel(plain, 30);
  EXPECT_TRUE(none.series.empty());
  EXPECT_EQ(none.title, "no islands in this run (slam_islands = 1, or not a SLAM run)");
  expectSeriesView(m, "island_view", none, "");
}

// A SLAM frame's typed island series say what its island metrics say (slam.h documents them).
TEST(ResultAdapters, SlamIslandSeriesMatchTheIslandMetrics) {
  SlamFrameResult r;
  r.island_log_evidence = {-3.0, -1.0, -std::numeric_limits<double>::infinity(), -1.5};
  r.best_island = 3;
  const auto s = r.series();
  ASSERT_EQ(s.size(), 5u);
  EXPECT_EQ(s[0].series, "best_island");
  EXPECT_DOUBLE_EQ(s[0].value, 3.0);
  EXPECT_EQ(s[1].series, "island_margin");
  EXPECT_DOUBLE_EQ(s[1].value, 0.5);
  EXPECT_EQ(s[2].series, "island_bf");
  EXPECT_EQ(s[2].index, 0);
  EXPECT_DOUBLE_EQ(s[2].value, -2.0);
  EXPECT_EQ(s[3].index, 1);
  EXPECT_DOUBLE_EQ(s[3].value, 0.0);
  EXPECT_EQ(s[4].index, 3);  // island 2 has no mass: no value
  r.island_log_evidence.resize(1);
  EXPECT_TRUE(r.series().empty());  // no islands
}

// SLAM with the log's map: each estimated landmark is paired with its true one (the same id
// when the estimator keeps the log's ids, else the nearest), drawn joined to it, and hovering
// tells its id and error.
TEST(ResultAdapters, EstimatedLandmarksShowTheirErrorToTheTrueMap) {
  MemoryDataset d;
  d.info_.name = "map";
  d.info_.format = "memory";
  Frame f;
  f.t = 0;
  d.frames.push_back(f);
  LandmarkMap truth;
  for (int i = 0; i < 2; ++i) {
    Landmark l;
    l.id = 12345 + i;
    l.position = Eigen::Vector3d(4.0 * i, 3.0, 0.0);
    truth.landmarks.push_back(l);
  }
  d.landmark_map = truth;
  d.finalize();
  SlamFrameResult r;
  r.frame = 0;
  SlamLandmark a;
  a.id = 12346;  // the log's id: paired by id, though nearer to 12345
  a.mean = Eigen::Vector3d(0.5, 3.0, 0.0);
  a.cov = Eigen::Matrix3d::Identity() * 0.01;
  r.map = {a};
  auto m = gui::mapModel(d, r, {});
  ASSERT_EQ(m.landmarks.size(), 1u);
  ASSERT_EQ(m.true_landmarks.size(), 2u);
  EXPECT_TRUE(m.landmarks[0].has_truth);
  EXPECT_TRUE(m.landmarks[0].truth_by_id);
  EXPECT_EQ(m.landmarks[0].truth_id, 12346);
  // Ids of the estimator's own (camera SLAM): the nearest true landmark.
  r.map[0].id = 7;
  m = gui::mapModel(d, r, {});
  EXPECT_FALSE(m.landmarks[0].truth_by_id);
  EXPECT_EQ(m.landmarks[0].truth_id, 12345);

  widgets::MapView v;
  v.resize(400, 300);
  v.setAttribute(Qt::WA_DontShowOnScreen);
  v.show();
  QApplication::processEvents();
  v.setModel(m);
  v.flushRender();
  QString estimate, trueOne;
  for (int y = 0; y < v.height(); y += 2)
    for (int x = 0; x < v.width(); x += 2) {
      const QString t = v.hoverText(QPoint(x, y));
      if (t.startsWith("landmark 7:")) estimate = t;
      if (t.startsWith("true landmark 12345:")) trueOne = t;
    }
  EXPECT_NE(estimate.indexOf("error 0.500 m in x-y"), -1) << estimate.toStdString();
  EXPECT_NE(estimate.indexOf("to true landmark 12345 (the nearest)"), -1) << estimate.toStdString();
  EXPECT_NE(estimate.indexOf("sd x 0.100 m"), -1) << estimate.toStdString();
  EXPECT_NE(trueOne.indexOf("estimated as landmark 7, error 0.500 m"), -1) << trueOne.toStdString();
  EXPECT_TRUE(v.hoverText(QPoint(1, 1)).isEmpty());
  // Hidden layers are not hovered.
  v.setLayerVisible("landmarks", false);
  v.setLayerVisible("true map", false);
  v.flushRender();
  for (int y = 0; y < v.height(); y += 4)
    for (int x = 0; x < v.width(); x += 4) ASSERT_TRUE(v.hoverText(QPoint(x, y)).isEmpty());
}
