// Controls that behave and start-up conventions: window-wide timeline keys, spin boxes that
// ignore the wheel unless focused, the estimator toolbar, parameter search and reset, the
// layout kept with QSettings, real-time playback that drops frames and says so, the map's
// camera (kept across frames, fit, follow, 2-D stays 2-D) and its legend toggles, --version,
// `monoscope PATH` and --size for single views.
#include <cmath>
#include <limits>

#include <QApplication>
#include <QComboBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QLineEdit>
#include <QTabBar>
#include <QTabWidget>
#include <QTest>
#include <QToolButton>
#include <QWheelEvent>
#include <gtest/gtest.h>

#include "main_window.h"
#include "monoscope/dataset.h"
#include "monoscope_widgets/assignment_view.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/map_view.h"
#include "monoscope_widgets/param_panel.h"
#include "monoscope_widgets/timeline.h"
#include "test_support.h"

using namespace monoscope;
using monoscope::gui::MainWindow;

namespace {

std::string writeLog(const std::string& dir, int frames = 40) {
  MemoryDataset d;
  d.info_.name = "controls";
  d.info_.format = "memory";
  for (int k = 0; k < frames; ++k) {
    Frame f;
    f.t = 5.0 + 0.1 * k;
    const double a = 0.05 * k;
    f.ground_truth = Pose2(2 * std::cos(a), 2 * std::sin(a), wrapTwoPi(a));
    f.odometry = Pose2(2.05 * std::cos(0.98 * a), 2.05 * std::sin(0.98 * a), wrapTwoPi(0.98 * a));
    d.frames.push_back(f);
  }
  LandmarkMap map;
  for (int i = 0; i < 3; ++i) {
    Landmark l;
    l.id = i + 1;
    l.position = Eigen::Vector3d(-2 + 2 * i, 3.0, 1.0);
    map.landmarks.push_back(l);
  }
  d.landmark_map = map;
  d.finalize();
  writeNativeLog(d, dir);
  return dir;
}

std::unique_ptr<MainWindow> shownWindow(bool keepLayout = false) {
  auto w = std::make_unique<MainWindow>(ParamSet(), QString(), keepLayout);
  w->setHeadless(true);
  w->resize(1100, 720);
  w->setAttribute(Qt::WA_DontShowOnScreen);
  w->show();
  for (int i = 0; i < 5; ++i) QApplication::processEvents(QEventLoop::AllEvents, 10);
  return w;
}

void wheel(QWidget* w, int delta) {
  QWheelEvent e(QPointF(5, 5), w->mapToGlobal(QPoint(5, 5)), QPoint(), QPoint(0, delta), Qt::NoButton,
                Qt::NoModifier, Qt::NoScrollPhase, false);
  QApplication::sendEvent(w, &e);
}

}  // namespace

TEST(GuiControls, TimelineKeysWorkWhereverTheFocusIs) {
  auto w = shownWindow();
  w->openPath(QString::fromStdString(writeLog(test::tempDir("log"))));
  w->waitIdle();
  ASSERT_TRUE(w->dataset()) << w->lastError().toStdString();
  QApplication::setActiveWindow(w.get());
  auto* tabs = w->findChild<QTabWidget*>("views");
  ASSERT_TRUE(tabs);
  const int tab = tabs->currentIndex();
  tabs->tabBar()->setFocus();
  QTest::keyClick(tabs->tabBar(), Qt::Key_Right);
  w->waitIdle();
  EXPECT_EQ(w->result()->frame, 1u);
  EXPECT_EQ(tabs->currentIndex(), tab) << "Right switched tabs instead of stepping";
  QTest::keyClick(w->paramPanel(), Qt::Key_End);
  w->waitIdle();
  EXPECT_EQ(w->result()->frame, 39u);
  QTest::keyClick(w->mapView(), Qt::Key_Home);
  w->waitIdle();
  EXPECT_EQ(w->result()->frame, 0u);
}

TEST(GuiControls, TheWheelChangesAParameterOnlyOnceItsEditorHasTheFocus) {
  auto w = shownWindow();
  auto* sb = qobject_cast<QDoubleSpinBox*>(w->paramPanel()->editor("alpha_for"));
  ASSERT_TRUE(sb);
  const double before = w->params().real("alpha_for");
  wheel(sb, 120);
  EXPECT_EQ(w->params().real("alpha_for"), before) << "the wheel over an unfocused box changed it";
  QApplication::setActiveWindow(w.get());
  sb->setFocus();
  ASSERT_TRUE(sb->hasFocus());
  wheel(sb, 120);
  EXPECT_GT(w->params().real("alpha_for"), before);
}

TEST(GuiControls, ParameterSearchAndResetOneAGroupAll) {
  auto w = shownWindow();
  auto* panel = w->paramPanel();
  auto* search = panel->findChild<QLineEdit*>("paramSearch");
  ASSERT_TRUE(search);
  QTest::keyClicks(search, "alpha_for");
  EXPECT_TRUE(panel->isShown("alpha_for"));
  EXPECT_FALSE(panel->isShown("seed"));
  EXPECT_GE(panel->setFilter("ALPHA"), 4);  // case-insensitive, name or help
  EXPECT_FALSE(panel->isShown("session_estimator"));
  EXPECT_EQ(panel->setFilter(""), static_cast<int>(ParamTable::global().defs().size()));
  const ParamSet defaults;
  std::string why;
  ASSERT_TRUE(panel->setValue("alpha_for", "0.3", &why)) << why;
  ASSERT_TRUE(panel->setValue("alpha_side", "0.4", &why)) << why;
  ASSERT_TRUE(panel->setValue("seed", "7", &why)) << why;
  EXPECT_EQ(panel->resetToDefault("alpha_for"), 1);
  EXPECT_EQ(w->params().real("alpha_for"), defaults.real("alpha_for"));
  EXPECT_EQ(w->params().real("alpha_side"), 0.4);
  const std::string motion = ParamTable::global().find("alpha_side")->group;
  EXPECT_EQ(panel->resetGroup(motion), 1);
  EXPECT_EQ(w->params().real("alpha_side"), defaults.real("alpha_side"));
  EXPECT_NE(w->params(), defaults);
  EXPECT_EQ(panel->resetAll(), 1);
  EXPECT_EQ(w->params(), defaults);
  EXPECT_EQ(panel->resetAll(), 0);  // nothing left to reset
}

TEST(GuiControls, EstimatorToolbarAndPanelStayInStep) {
  auto w = shownWindow();
  auto* box = w->estimatorBox();
  ASSERT_TRUE(box);
  EXPECT_EQ(box->currentText().toStdString(), w->params().choice("session_estimator"));
  box->setCurrentText("slam");
  emit box->activated(box->currentIndex());
  EXPECT_EQ(w->params().choice("session_estimator"), "slam");
  std::string why;
  ASSERT_TRUE(w->paramPanel()->setValue("session_estimator", "mcl", &why)) << why;
  EXPECT_EQ(box->currentText(), "mcl");
}

TEST(GuiControls, LayoutIsKeptBetweenRuns) {
  {
    auto w = shownWindow(/*keepLayout=*/true);
    w->findChild<QTabWidget*>("views")->setCurrentIndex(3);
    w->findChild<QDockWidget*>("parametersDock")->hide();
    w->close();
  }
  auto w = shownWindow(/*keepLayout=*/true);
  EXPECT_EQ(w->findChild<QTabWidget*>("views")->currentIndex(), 3);
  EXPECT_TRUE(w->findChild<QDockWidget*>("parametersDock")->isHidden());
  // Put it back for the other tests.
  w->findChild<QDockWidget*>("parametersDock")->show();
  w->findChild<QTabWidget*>("views")->setCurrentIndex(0);
  w->close();
}

// Playback keeps the log's time on the wall clock: a display slower than the log's 100 Hz
// skips to the frame due and counts the frames it dropped.
TEST(GuiControls, PlaybackKeepsRealTimeAndSaysWhatItDropped) {
  widgets::Timeline t;
  std::vector<double> times;
  for (int k = 0; k < 400; ++k) times.push_back(0.01 * k);
  t.setFrames(times);
  double now = 0.0;
  t.setClock([&now] { return now; });
  std::vector<long> shown;
  QObject::connect(&t, &widgets::Timeline::seekRequested, [&](long k) {
    now += 0.05;  // each frame takes 50 ms to show
    shown.push_back(k);
    t.setCurrent(k);
  });
  t.setCurrent(0);
  t.setSpeed(1.0);
  t.setPlaying(true);
  for (int i = 0; i < 200 && shown.size() < 20; ++i) QApplication::processEvents(QEventLoop::AllEvents, 5);
  t.setPlaying(false);
  ASSERT_GE(shown.size(), 20u);
  // Frame i was requested 0.05 i s after the start: the frame due then (5 i, give or take one
  // for rounding).
  EXPECT_NEAR(static_cast<double>(shown[9]), 45.0, 1.0);
  EXPECT_GT(t.droppedFrames(), 40);
  EXPECT_TRUE(t.findChild<QLabel*>("info")->text().contains("dropped")) << t.findChild<QLabel*>("info")->text().toStdString();
  // As fast as possible: every frame.
  shown.clear();
  t.setCurrent(0);
  t.setSpeed(0.0);
  t.setPlaying(true);
  for (int i = 0; i < 200 && shown.size() < 10; ++i) QApplication::processEvents(QEventLoop::AllEvents, 5);
  t.setPlaying(false);
  ASSERT_GE(shown.size(), 10u);
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(shown[i], static_cast<long>(i + 1));
  EXPECT_EQ(t.droppedFrames(), 0);
}

TEST(GuiControls, MapCameraKeepsZoomAndPanAndStaysTwoD) {
  auto w = shownWindow();
  w->openPath(QString::fromStdString(writeLog(test::tempDir("log"))));
  w->waitIdle();
  ASSERT_TRUE(w->dataset());
  auto* map = w->mapView();
  w->grabView("map");
  const double fitted = map->cameraScale();
  EXPECT_TRUE(map->autoFit());
  wheel(map, 120);  // zoom in
  EXPECT_FALSE(map->autoFit());
  const double zoomed = map->cameraScale();
  EXPECT_LT(zoomed, fitted);
  // A left drag pans: the view stays a top view.
  const QPoint c = map->rect().center();
  QTest::mousePress(map, Qt::LeftButton, {}, c);
  QMouseEvent move(QEvent::MouseMove, c + QPoint(40, 25), Qt::NoButton, Qt::LeftButton, Qt::NoModifier);
  QApplication::sendEvent(map, &move);
  QTest::mouseRelease(map, Qt::LeftButton, {}, c + QPoint(40, 25));
  const auto dir = map->cameraDirection();
  EXPECT_NEAR(dir[2], -1.0, 1e-9) << "a left drag tilted the 2-D map";
  const auto focus = map->cameraFocus();
  // Frames later the zoom and the pan are kept.
  w->seek(20);
  w->waitIdle();
  w->grabView("map");
  EXPECT_DOUBLE_EQ(map->cameraScale(), zoomed);
  EXPECT_EQ(map->cameraFocus(), focus);
  // Follow robot: the estimate at the centre, at the user's zoom.
  map->setFollow(true);
  w->grabView("map");
  EXPECT_NEAR(map->cameraFocus()[0], w->result()->estimate.x, 1e-9);
  EXPECT_NEAR(map->cameraFocus()[1], w->result()->estimate.y, 1e-9);
  EXPECT_DOUBLE_EQ(map->cameraScale(), zoomed);
  map->setFollow(false);
  // Fit: the whole log again.
  w->findChild<QToolButton*>("mapFit")->click();
  w->grabView("map");
  EXPECT_TRUE(map->autoFit());
  EXPECT_DOUBLE_EQ(map->cameraScale(), fitted);
}

TEST(GuiControls, LegendTogglesTheMapLayers) {
  auto w = shownWindow();
  auto* map = w->mapView();
  for (const auto& layer : widgets::MapView::layerNames()) {
    auto* b = w->findChild<QToolButton*>(QString::fromStdString("layer " + layer));
    ASSERT_TRUE(b) << layer;
    EXPECT_TRUE(map->layerVisible(layer));
    b->click();
    EXPECT_FALSE(map->layerVisible(layer)) << layer;
    b->click();
    EXPECT_TRUE(map->layerVisible(layer)) << layer;
  }
}

TEST(GuiControlsHeadless, VersionOnBothPrograms) {
  auto r = test::runCommand(std::string(MONOSCOPE_GUI_PATH) + " --version");
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("monoscope 0."), std::string::npos) << r.out;
  r = test::runCommand(std::string(MONOSCOPE_CLI_PATH) + " --version");
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("monoscope-cli 0."), std::string::npos) << r.out;
  // Without any display, too.
  r = test::runCommand("env -u DISPLAY " + std::string(MONOSCOPE_GUI_PATH) + " --version");
  EXPECT_EQ(r.exitCode, 0) << r.err;
  r = test::runCommand(std::string(MONOSCOPE_GUI_PATH) + " --help");
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("--dataset"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("PATH"), std::string::npos) << r.out;
}

// `monoscope PATH` opens the log (the desktop file's Exec=monoscope %f), and every single view
// honours --size; Qt's own options are accepted.
TEST(GuiControlsHeadless, PathArgumentAndEveryViewHonoursSize) {
  const std::string dir = writeLog(test::tempDir("log"));
  const std::string out = test::tempDir("shot");
  for (const QString& v : MainWindow::viewNames()) {
    const std::string png = out + "/" + v.toStdString() + ".png";
    const auto r = test::runCommand(std::string(MONOSCOPE_GUI_PATH) + " -style Fusion --offscreen " + dir +
                                    " --frame 5 --view " + v.toStdString() + " --size 800x600 --screenshot " + png);
    ASSERT_EQ(r.exitCode, 0) << v.toStdString() << ": " << r.err;
    EXPECT_EQ(QImage(QString::fromStdString(png)).size(), QSize(800, 600)) << v.toStdString();
  }
  const auto r = test::runCommand(std::string(MONOSCOPE_GUI_PATH) + " --offscreen " + dir + " " + dir +
                                  " --screenshot " + out + "/x.png");
  EXPECT_EQ(r.exitCode, 2) << r.err;
}

// Readable matching: outcome counts and toggles, predictions outside the image not drawn, zoom
// about the cursor; the cost matrix shows the rows and columns that matter.
TEST(GuiMatching, ImageOutcomesZoomAndTheFilteredCostMatrix) {
  widgets::ImageViewModel m;
  m.image = QImage(200, 100, QImage::Format_RGB888);
  m.image.fill(Qt::darkGray);
  m.features = {{20, 20, 8, -1, 1}, {60, 40, 8, -1, 1}, {120, 70, 8, -1, -1}};
  m.outcome = {widgets::FeatureOutcome::Matched, widgets::FeatureOutcome::NewCandidate,
               widgets::FeatureOutcome::GatedOut};
  m.matched_prediction = {0, -1, -1};
  m.best_gated_prediction = {-1, -1, 1};
  widgets::ImagePrediction in, out;
  in.x = 22;
  in.y = 21;
  out.x = 400;  // outside the image: not drawn
  out.y = 50;
  m.predictions = {in, out};
  widgets::ImageView v;
  v.resize(400, 200);
  v.setModel(m);
  EXPECT_EQ(v.outcomeCount(widgets::FeatureOutcome::Matched), 1);
  EXPECT_EQ(v.outcomeCount(widgets::FeatureOutcome::GatedOut), 1);
  const QImage all = v.grab().toImage();
  v.setOutcomeVisible(widgets::FeatureOutcome::GatedOut, false);
  EXPECT_FALSE(v.outcomeVisible(widgets::FeatureOutcome::GatedOut));
  EXPECT_NE(v.grab().toImage(), all);
  v.setOutcomeVisible(widgets::FeatureOutcome::GatedOut, true);
  EXPECT_EQ(v.grab().toImage(), all);
  // Zoom about a point: the pixel under it stays under it.
  const QPointF at = v.toWidget(QPointF(60, 40));
  v.zoomAt(at, 4.0);
  EXPECT_DOUBLE_EQ(v.zoom(), 4.0);
  EXPECT_NEAR(v.toWidget(QPointF(60, 40)).x(), at.x(), 1e-9);
  EXPECT_NEAR(v.toWidget(QPointF(60, 40)).y(), at.y(), 1e-9);
  v.resetView();
  EXPECT_EQ(v.grab().toImage(), all);

  widgets::AssignmentViewModel a;
  const double inf = std::numeric_limits<double>::infinity();
  a.cost = {{1, inf, 2}, {inf, inf, inf}, {3, inf, 0.5}};
  a.row_to_col = {0, -1, 2};
  widgets::AssignmentView av;
  av.resize(300, 200);
  av.setModel(a);
  EXPECT_EQ(av.shownRows(), (std::vector<int>{0, 2}));
  EXPECT_EQ(av.shownCols(), (std::vector<int>{0, 2}));
  av.selectCell(1, 1);  // a selection is always shown
  EXPECT_EQ(av.shownRows(), (std::vector<int>{0, 1, 2}));
  av.setGatedOnly(false);
  EXPECT_EQ(av.shownCols(), (std::vector<int>{0, 1, 2}));
}
