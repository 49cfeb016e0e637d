// The tool with a log open: opening (good, malformed, MRCLAM), stepping forward and back
// (views equal), seeking, re-running after a parameter change, the headless command line.
#include <fstream>

#include <QApplication>
#include <QTest>
#include <gtest/gtest.h>

#include "image_compare.h"
#include "gui_test_helpers.h"
#include "main_window.h"
#include "monoscope/dataset.h"
#include "monoscope/evaluation.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/param_panel.h"
#include "monoscope_widgets/map_view.h"
#include "monoscope_widgets/timeline.h"
#include "test_support.h"

using namespace monoscope;
using monoscope::gui::MainWindow;

namespace {

// A small native log: a circle of odometry with ground truth and a landmark map.
std::string writeSmallLog(const std::string& dir, int frames = 60) {
  test::CircleLog log;
  log.frames = frames;
  return test::writeCircleLog(dir, log);
}

using test::shownWindow;

}  // namespace

TEST(GuiSession, OpensANativeLogAndSeeks) {
  const std::string dir = writeSmallLog(test::tempDir("log"));
  auto w = shownWindow();
  w->openPath(QString::fromStdString(dir));
  w->waitIdle();
  ASSERT_TRUE(w->dataset()) << w->lastError().toStdString();
  EXPECT_EQ(w->dataset()->size(), 60u);
  EXPECT_EQ(w->timeline()->frameCount(), 60u);
  ASSERT_TRUE(w->result());
  EXPECT_EQ(w->result()->frame, 0u);
  w->seek(42);
  w->waitIdle();
  EXPECT_EQ(w->result()->frame, 42u);
  EXPECT_EQ(w->timeline()->current(), 42);
  // The map shows the odometry and ground truth up to the frame, and the landmarks.
  const auto& m = w->mapView()->model();
  ASSERT_GE(m.trajectories.size(), 2u);
  EXPECT_EQ(m.trajectories[0].poses.size(), 43u);
  EXPECT_EQ(m.landmarks.size(), 4u);
}

TEST(GuiSession, StepForwardThenBackGivesTheSameViews) {
  const std::string dir = writeSmallLog(test::tempDir("log"));
  auto w = shownWindow();
  w->openPath(QString::fromStdString(dir));
  w->seek(20);
  const QImage forward = w->grabView("map");
  const QImage forwardWin = w->grabView("window");
  w->seek(21);
  w->waitIdle();
  const QImage next = w->grabView("map");
  EXPECT_GT(test::compareImages(next, forward).fractionDifferent, 0.0) << "frame 21 looks like 20";
  w->seek(20);  // back
  const QImage back = w->grabView("map");
  EXPECT_EQ(test::compareImages(back, forward).fractionDifferent, 0.0);
  EXPECT_EQ(test::compareImages(w->grabView("window"), forwardWin).fractionDifferent, 0.0);
}

TEST(GuiSession, KeyboardStepsThroughTheTimeline) {
  const std::string dir = writeSmallLog(test::tempDir("log"));
  auto w = shownWindow();
  w->openPath(QString::fromStdString(dir));
  w->waitIdle();
  QTest::keyClick(w->timeline(), Qt::Key_Right);
  w->waitIdle();
  QTest::keyClick(w->timeline(), Qt::Key_Right);
  w->waitIdle();
  EXPECT_EQ(w->result()->frame, 2u);
  QTest::keyClick(w->timeline(), Qt::Key_End);
  w->waitIdle();
  EXPECT_EQ(w->result()->frame, 59u);
  QTest::keyClick(w->timeline(), Qt::Key_Left);
  w->waitIdle();
  EXPECT_EQ(w->result()->frame, 58u);
}

TEST(GuiSession, MalformedLogGivesClearErrorAndKeepsThePreviousSession) {
  const std::string good = writeSmallLog(test::tempDir("log"));
  const std::string bad = writeSmallLog(test::tempDir("bad"), 10);
  {  // Corrupt line 3 of the odometry.
    std::ifstream in(bad + "/odometry.txt");
    std::string all, line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      all += (n == 3 ? std::string("10.2 0.5 nonsense 0.1") : line) + "\n";
    }
    in.close();
    std::ofstream(bad + "/odometry.txt") << all;
  }
  auto w = shownWindow();
  w->openPath(QString::fromStdString(good));
  w->seek(7);
  w->waitIdle();
  ASSERT_TRUE(w->dataset());
  std::string why;
  ASSERT_TRUE(w->paramPanel()->setValue("alpha_side", "0.45", &why)) << why;
  w->waitIdle();
  const auto before = w->dataset();
  const ParamSet paramsBefore = w->params();
  w->openPath(QString::fromStdString(bad));
  w->waitIdle();
  EXPECT_TRUE(w->lastError().contains("odometry.txt")) << w->lastError().toStdString();
  EXPECT_TRUE(w->lastError().contains(":3")) << w->lastError().toStdString();
  EXPECT_EQ(w->dataset(), before);  // the previous session stays open, with its parameters
  EXPECT_EQ(w->params(), paramsBefore);
  EXPECT_EQ(w->result()->frame, 7u);
  w->seek(9);
  w->waitIdle();
  EXPECT_EQ(w->result()->frame, 9u);
  w->openPath("/nonexistent/monoscope-log");
  w->waitIdle();
  EXPECT_TRUE(w->lastError().contains("/nonexistent/monoscope-log")) << w->lastError().toStdString();
  EXPECT_EQ(w->dataset(), before);
}

TEST(GuiSession, OpensRealMrclamDataBearingOnly) {
  MONOSCOPE_REQUIRE_SHARED_DATA("mrclam/MRCLAM_Dataset6");
  auto w = shownWindow();
  w->openPath(QString::fromStdString(test::sharedDataDir() + "/mrclam/MRCLAM_Dataset6#robot3"));
  w->waitIdle();
  ASSERT_TRUE(w->dataset()) << w->lastError().toStdString();
  EXPECT_TRUE(w->dataset()->info().has_bearings);
  EXPECT_GT(w->dataset()->size(), 1000u);
  EXPECT_EQ(w->mapView()->model().landmarks.size(), 15u);
  // The suffix picked the robot: the panel shows it (it showed the default, 1).
  EXPECT_EQ(w->params().raw("data_robot"), 3.0);
  EXPECT_TRUE(w->paramsModified());
}

TEST(GuiSession, ParameterChangeReRunsTheSession) {
  const std::string dir = writeSmallLog(test::tempDir("log"));
  auto w = shownWindow();
  w->openPath(QString::fromStdString(dir));
  w->seek(30);
  w->waitIdle();
  const auto before = w->result();
  std::string why;
  ParamSet p = w->params();
  ASSERT_TRUE(p.setText("alpha_for", "0.2", &why));
  w->setRerunFromStart(true);
  w->setParams(p);
  w->waitIdle();
  ASSERT_TRUE(w->result());
  EXPECT_NE(w->result(), before);  // recomputed
  EXPECT_EQ(w->result()->frame, 30u);
}

TEST(GuiSession, ExportsRecordTheirParametersAndTheModifiedIndicator) {
  const std::string dir = writeSmallLog(test::tempDir("log"));
  const std::string out = test::tempDir("export");
  auto w = shownWindow();
  EXPECT_FALSE(w->paramsModified());
  std::string why;
  ASSERT_TRUE(w->paramPanel()->setValue("alpha_rot", "0.4", &why)) << why;
  EXPECT_TRUE(w->paramsModified());
  EXPECT_TRUE(w->windowTitle().contains("modified"));
  QString err;
  ASSERT_TRUE(w->saveParams(QString::fromStdString(out + "/p.json"), &err));
  EXPECT_FALSE(w->paramsModified());
  w->openPath(QString::fromStdString(dir));
  w->seek(29);
  for (const char* kind : {"tum", "kitti", "map", "metrics"}) {
    const std::string path = out + "/" + kind + ".txt";
    ASSERT_TRUE(w->exportData(kind, QString::fromStdString(path), &err)) << kind << err.toStdString();
    ParamSet used;
    used.load(path + ".params.json");
    EXPECT_EQ(used.real("alpha_rot"), 0.4) << kind;
  }
  const auto tum = readTrajectory(out + "/tum.txt");
  EXPECT_EQ(tum.size(), 30u);
  const std::string csv = test::readFile(out + "/metrics.txt");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 31);
}

TEST(GuiHeadlessSession, ScreenshotOfAFrameAndBadDatasetExit) {
  const std::string dir = writeSmallLog(test::tempDir("log"));
  const std::string out = test::tempDir("shot");
  const std::string gui = MONOSCOPE_GUI_PATH;
  auto r = test::runCommand(gui + " --offscreen --dataset " + dir + " --frame 25 --view map --screenshot " + out +
                            "/map.png --size 900x600");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  QImage img(QString::fromStdString(out + "/map.png"));
  EXPECT_FALSE(img.isNull());
  r = test::runCommand(gui + " --offscreen --dataset /nonexistent/log --screenshot " + out + "/x.png");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("/nonexistent/log"), std::string::npos) << r.err;
  r = test::runCommand(gui + " --offscreen --dataset " + dir + " --frame 60 --screenshot " + out + "/x.png");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("past the last frame"), std::string::npos) << r.err;
  r = test::runCommand(gui + " --offscreen --dataset " + dir + " --view bogus --screenshot " + out + "/x.png");
  EXPECT_EQ(r.exitCode, 2);
}

// Only the shown views are adapted to a new result (the map tab and the image pane here), once
// per event-loop pass however many results arrive; a hidden view catches up when shown.
TEST(GuiSession, OnlyTheShownViewsFollowTheResults) {
  const std::string dir = writeSmallLog(test::tempDir("log"));
  auto w = shownWindow();
  w->openPath(QString::fromStdString(dir));
  w->waitIdle();
  ASSERT_TRUE(w->dataset()) << w->lastError().toStdString();
  const int map0 = w->viewUpdates("map"), image0 = w->viewUpdates("image");
  EXPECT_GE(map0, 1);
  for (long k = 1; k <= 10; ++k) {
    w->seek(k);
    w->waitIdle();
  }
  EXPECT_EQ(w->viewUpdates("map"), map0 + 10);
  EXPECT_EQ(w->viewUpdates("image"), image0 + 10);
  EXPECT_EQ(w->viewUpdates("particles"), 0);
  EXPECT_EQ(w->viewUpdates("assignment"), 0);
  // Five results delivered before the event loop runs: one adaptation, of the last.
  const auto track = std::make_shared<std::vector<FrameSummary>>();
  for (int i = 0; i < 5; ++i) w->onResult(w->result(), track);
  QApplication::processEvents();
  EXPECT_EQ(w->viewUpdates("map"), map0 + 11);
  // Showing a hidden view adapts it once.
  w->grabView("particles");
  EXPECT_EQ(w->viewUpdates("particles"), 1);
  w->grabView("particles");
  EXPECT_EQ(w->viewUpdates("particles"), 1);
}
