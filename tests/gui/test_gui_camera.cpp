// The tool on a simulator CAMERA log (images, no bearings, a SURF landmark map: generated once
// into the test cache by the gui_demo_log fixture, tests/gui/CMakeLists.txt), with MCL's camera
// mode: per frame the project's SURF keypoints, their Hungarian assignment against the map's
// predicted landmarks (descriptor + spatial cost) and its cost matrix reach the image and
// assignment views. Baselines at a fixed frame; regenerate with MONOSCOPE_UPDATE_BASELINES=1.
#include <QApplication>
#include <QTest>
#include <cstdlib>
#include <gtest/gtest.h>

#include "image_compare.h"
#include "main_window.h"
#include "monoscope/estimators.h"
#include "monoscope/slam.h"
#include "monoscope/slam_refine.h"
#include "monoscope_widgets/assignment_view.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/map_view.h"
#include "test_support.h"

using namespace monoscope;
using monoscope::gui::MainWindow;

namespace {
// A headless window (fixed size) with the camera log the gui_demo_log fixture writes into the
// test cache opened; nullptr (a failure) when XDG_CACHE_HOME is not set.
std::unique_ptr<MainWindow> windowOnCameraLog(const ParamSet& p) {
  const char* cache = std::getenv("XDG_CACHE_HOME");
  if (!cache) {
    ADD_FAILURE() << "the GUI tests run with XDG_CACHE_HOME set (tests/gui/CMakeLists.txt)";
    return nullptr;
  }
  auto w = std::make_unique<MainWindow>(p);
  w->setHeadless(true);
  w->resize(1280, 860);
  w->setAttribute(Qt::WA_DontShowOnScreen);
  w->show();
  for (int i = 0; i < 5; ++i) QApplication::processEvents(QEventLoop::AllEvents, 10);
  w->openPath(QString(cache) + "/camera-log");
  w->waitIdle();
  return w;
}
}  // namespace

TEST(GuiCamera, SurfMatchesAndHungarianAssignmentOverTheImage) {
  ParamSet p;
  p.setOrThrow("session_estimator", std::string("mcl"));
  p.setOrThrow("mcl_particles", 1000.0);
  const auto w = windowOnCameraLog(p);
  ASSERT_TRUE(w);
  ASSERT_TRUE(w->dataset()) << w->lastError().toStdString();
  constexpr long kFrame = 12;
  w->seek(kFrame);
  w->waitIdle();
  ASSERT_TRUE(w->result());
  const auto* r = dynamic_cast<const MclSessionResult*>(w->result().get());
  ASSERT_NE(r, nullptr);
  // The camera path ran: keypoints, candidate landmarks, a cost matrix and matches.
  EXPECT_GT(r->mcl.keypoints.size(), 100u);
  EXPECT_GT(r->mcl.match.landmarks, 20);
  EXPECT_GT(r->mcl.match.matches.size(), 20u);
  // ... and reached the views: one feature per keypoint, matched ones drawn to a prediction,
  // the heat map with the matcher's rows and columns and its chosen pairs.
  const widgets::ImageViewModel& im = w->imageView()->model();
  EXPECT_EQ(im.features.size(), r->mcl.keypoints.size());
  EXPECT_EQ(im.predictions.size(), static_cast<std::size_t>(r->mcl.match.landmarks));
  std::size_t matched = 0;
  for (std::size_t j = 0; j < im.outcome.size(); ++j)
    if (im.outcome[j] == widgets::FeatureOutcome::Matched) ++matched;
  EXPECT_EQ(matched, r->mcl.match.matches.size());
  const widgets::AssignmentViewModel& am = w->assignmentView()->model();
  ASSERT_EQ(am.cost.size(), static_cast<std::size_t>(r->mcl.match.landmarks));
  EXPECT_EQ(am.cost[0].size(), static_cast<std::size_t>(r->mcl.match.features));
  std::size_t chosen = 0;
  for (int c : am.row_to_col) chosen += c >= 0 ? 1u : 0u;
  EXPECT_EQ(chosen, r->mcl.match.matches.size());
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(w->grabView("image"), "camera_image", 0.0005, &msg)) << msg.toStdString();
  EXPECT_TRUE(test::matchesBaseline(w->grabView("assignment"), "camera_assignment", 0.0005, &msg))
      << msg.toStdString();

  // The selection follows both ways. A click on a chosen cell of the matrix selects its
  // feature in the image...
  widgets::AssignmentView* av = w->assignmentView();
  int r0 = -1;
  for (std::size_t i = 0; i < am.row_to_col.size() && r0 < 0; ++i)
    if (am.row_to_col[i] >= 0) r0 = static_cast<int>(i);
  ASSERT_GE(r0, 0);
  const int c0 = am.row_to_col[static_cast<std::size_t>(r0)];
  av->zoomAt(QPointF(av->width() / 2.0, av->height() / 2.0), 8.0);  // cells big enough to click
  av->selectCell(r0, c0);  // scrolls the zoomed matrix to it
  QPoint cellPos(-1, -1);
  for (int y = 0; y < av->height() && cellPos.x() < 0; ++y)
    for (int x = 0; x < av->width(); ++x)
      if (av->cellAt(QPoint(x, y)) == std::make_pair(r0, c0)) {
        cellPos = QPoint(x + 2, y + 2);
        break;
      }
  ASSERT_GE(cellPos.x(), 0) << "the selected cell is not in the zoomed window";
  av->selectCell(-1, -1);
  QTest::mouseClick(av, Qt::LeftButton, Qt::NoModifier, cellPos);
  EXPECT_EQ(av->selectedCell(), std::make_pair(r0, c0));
  EXPECT_EQ(w->imageView()->selectedFeature(), c0);
  // ... and a click on a feature in the image selects its cell in the matrix.
  widgets::ImageView* iv = w->imageView();
  const auto& f = im.features[static_cast<std::size_t>(am.row_to_col.back() >= 0 ? am.row_to_col.back() : c0)];
  QTest::mouseClick(iv, Qt::LeftButton, Qt::NoModifier, iv->toWidget(QPointF(f.x, f.y)).toPoint());
  const int picked = iv->selectedFeature();
  ASSERT_GE(picked, 0);
  const int pr = im.matched_prediction[static_cast<std::size_t>(picked)];
  EXPECT_EQ(av->selectedCell(), std::make_pair(pr, picked));
}

// FastSLAM on the same camera log (no map given): its per-frame association (rows = the
// landmarks in view, then the candidates in view) reaches the image and assignment views the
// same way, and the map view draws its landmarks, the ones matched this frame marked.
TEST(GuiCamera, SlamAssociationReachesTheViews) {
  ParamSet p;
  p.setOrThrow("session_estimator", std::string("slam"));
  p.setOrThrow("slam_particles", 30.0);
  const auto w = windowOnCameraLog(p);
  ASSERT_TRUE(w);
  ASSERT_TRUE(w->dataset()) << w->lastError().toStdString();
  w->seek(20);
  w->waitIdle();
  ASSERT_TRUE(w->result()) << w->lastError().toStdString();
  const auto* r = dynamic_cast<const SlamFrameResult*>(w->result().get());
  ASSERT_NE(r, nullptr);
  EXPECT_GT(r->keypoints.size(), 100u);
  EXPECT_GT(r->landmark_count, 20u);
  const MatchResult& mr = r->match.match;
  ASSERT_GT(mr.landmarks, 20);
  ASSERT_EQ(r->match.row_ids.size(), static_cast<std::size_t>(mr.landmarks));
  std::size_t candRows = 0;
  for (auto c : r->match.row_is_candidate) candRows += c;
  EXPECT_GT(candRows, 0u);
  EXPECT_LT(candRows, static_cast<std::size_t>(mr.landmarks));
  const widgets::ImageViewModel& im = w->imageView()->model();
  EXPECT_EQ(im.features.size(), r->keypoints.size());
  EXPECT_EQ(im.predictions.size(), static_cast<std::size_t>(mr.landmarks));
  std::size_t matched = 0;
  for (auto o : im.outcome) matched += o == widgets::FeatureOutcome::Matched;
  EXPECT_EQ(matched, mr.matches.size());
  EXPECT_GT(matched, 20u);
  const widgets::AssignmentViewModel& am = w->assignmentView()->model();
  ASSERT_EQ(am.cost.size(), static_cast<std::size_t>(mr.landmarks));
  EXPECT_EQ(am.row_ids, r->match.row_ids);
  auto hasTrajectory = [&](const std::string& name) {
    for (const auto& t : w->mapView()->model().trajectories)
      if (t.name == name) return true;
    return false;
  };
  auto hasRefined = [&] { return hasTrajectory("refined"); };
  EXPECT_FALSE(hasRefined());
  EXPECT_FALSE(hasTrajectory("smoothed"));
  EXPECT_TRUE(w->mapView()->model().refined_landmarks.empty());
  EXPECT_TRUE(w->mapView()->model().smoothed_landmarks.empty());

  // The last frame carries the bundle adjustment of the run (slam_refine): the map view draws
  // the refined path and map beside the filter's.
  w->seek(29);
  w->waitIdle();
  const auto* last = dynamic_cast<const SlamFrameResult*>(w->result().get());
  ASSERT_NE(last, nullptr);
  ASSERT_TRUE(last->refined) << "no bundle adjustment at the last frame";
  EXPECT_EQ(last->refined->path.size(), 30u);
  EXPECT_TRUE(hasRefined());
  EXPECT_EQ(w->mapView()->model().refined_landmarks.size(), last->refined->map.size());
  EXPECT_GT(last->refined->map.size(), 20u);
  // And the cloud's smoothed estimate (slam_smooth_temper), drawn too.
  ASSERT_TRUE(last->smoothed) << "no smoothed estimate at the last frame";
  EXPECT_EQ(last->smoothed->path.size(), 30u);
  EXPECT_TRUE(hasTrajectory("smoothed"));
  EXPECT_EQ(w->mapView()->model().smoothed_landmarks.size(), last->smoothed->map.size());
  EXPECT_GT(last->smoothed->map.size(), 20u);
  // Back one frame: the filter's alone again.
  w->seek(28);
  w->waitIdle();
  EXPECT_FALSE(hasRefined());
  EXPECT_FALSE(hasTrajectory("smoothed"));
}
