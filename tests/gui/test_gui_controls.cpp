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
#include <QProgressBar>
#include <QRegularExpression>
#include <QTabBar>
#include <QTabWidget>
#include <QTest>
#include <QToolButton>
#include <QWheelEvent>
#include <gtest/gtest.h>

#include "gui_test_helpers.h"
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

// The controls' log: 40 frames from t = 5 s, three landmarks.
std::string writeLog(const std::string& dir) {
  test::CircleLog log;
  log.name = "controls";
  log.frames = 40;
  log.t0_s = 5.0;
  log.landmarks = 3;
  log.first_x_m = -2.0;
  log.landmark_y_m = 3.0;
  return test::writeCircleLog(dir, log);
}

using test::shownWindow;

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

TEST(GuiControls, CancelStopsALongRunAndSaysAtWhichFrame) {
  // The demo log (300 frames) with MCL and 200 000 particles (a minute of work if not
  // cancelled), never computed ahead, one snapshot (at frame 0).
  auto w = shownWindow();
  ParamSet p = w->params();
  std::string why;
  ASSERT_TRUE(p.applyOverride("session_prefetch=false", &why)) << why;
  ASSERT_TRUE(p.applyOverride("session_estimator=mcl", &why)) << why;
  ASSERT_TRUE(p.applyOverride("mcl_particles=200000", &why)) << why;
  ASSERT_TRUE(p.applyOverride("session_snapshot_every=100000", &why)) << why;
  w->setParams(p);
  w->openDemo();
  w->waitIdle();
  ASSERT_TRUE(w->dataset()) << w->lastError().toStdString();
  auto* cancel = w->findChild<QToolButton*>("cancel");
  auto* progress = w->findChild<QProgressBar*>("progress");
  auto* status = w->findChild<QLabel*>("status");
  ASSERT_TRUE(cancel && progress && status);
  // Cancel as soon as the run reports progress (as a user would, seeing the bar).
  QString shown;
  QObject::connect(progress, &QProgressBar::valueChanged, cancel, [&](int v) {
    if (v > 0 && shown.isEmpty() && cancel->isEnabled()) {
      shown = progress->text();
      cancel->click();
    }
  });
  w->seek(299);
  w->waitIdle();
  ASSERT_FALSE(shown.isEmpty()) << "the long run showed no progress";
  EXPECT_TRUE(shown.startsWith("seeking: ")) << shown.toStdString();
  EXPECT_TRUE(shown.endsWith(" of 299 frames")) << shown.toStdString();
  const QRegularExpressionMatch m =
      QRegularExpression("^Cancelled: stopped at frame (\\d+)").match(status->text());
  ASSERT_TRUE(m.hasMatch()) << status->text().toStdString();
  const long k = m.captured(1).toLong();
  EXPECT_EQ(k, static_cast<long>(w->result()->frame));
  EXPECT_EQ(k, w->timeline()->current());
  EXPECT_LT(k, 299) << "cancel did not stop the run";
  EXPECT_FALSE(cancel->isEnabled());
  EXPECT_FALSE(progress->isVisible());
}

TEST(GuiMatching, CostMatrixZoomsAboutTheWheelAndItsLabelsFit) {
  // 300 landmarks with five-digit ids x 3000 features; the gate allows a band.
  widgets::AssignmentViewModel a;
  const double inf = std::numeric_limits<double>::infinity();
  constexpr int kRows = 300, kCols = 3000;
  for (int r = 0; r < kRows; ++r) {
    std::vector<double> row(kCols, inf);
    for (int c = 10 * r; c < 10 * r + 3; ++c) row[static_cast<std::size_t>(c)] = 0.1 * (c - 10 * r);
    a.cost.push_back(row);
    a.row_to_col.push_back(10 * r);
    a.row_ids.push_back(90000 + 7 * r);
  }
  widgets::AssignmentView av;
  av.resize(480, 360);
  av.setModel(a);
  ASSERT_EQ(av.shownRows().size(), 300u);
  ASSERT_EQ(av.shownCols().size(), 900u);
  // The row labels fit: the grid starts right of the widest id.
  int left = -1;
  for (int x = 0; x < av.width() && left < 0; ++x)
    if (av.cellAt(QPoint(x, av.height() / 2)).first >= 0) left = x;
  EXPECT_GT(left, av.fontMetrics().horizontalAdvance("92093") + 2);
  // The wheel zooms about the cursor: the cell under it stays under it.
  const QPoint at(300, 200);
  const auto before = av.cellAt(at);
  ASSERT_GE(before.first, 0);
  for (int i = 0; i < 6; ++i) {
    QWheelEvent e(QPointF(at), av.mapToGlobal(at), QPoint(), QPoint(0, 120), Qt::NoButton, Qt::NoModifier,
                  Qt::NoScrollPhase, false);
    QApplication::sendEvent(&av, &e);
  }
  EXPECT_GT(av.zoom(), 3.0);
  EXPECT_LT(av.visibleRows(), 100.0);
  EXPECT_EQ(av.cellAt(at), before);
  // A selection outside the zoomed window is scrolled into it.
  av.selectCell(0, 0);
  bool seen = false;
  for (int y = 0; y < av.height() && !seen; y += 2)
    for (int x = 0; x < av.width() && !seen; x += 2) seen = av.cellAt(QPoint(x, y)) == std::make_pair(0, 0);
  EXPECT_TRUE(seen);
  EXPECT_NE(av.cellText(0, 0).indexOf("landmark 90000 x feature 0"), -1) << av.cellText(0, 0).toStdString();
  EXPECT_NE(av.cellText(0, 5).indexOf("forbidden"), -1);
  // A double click fits again.
  QTest::mouseDClick(&av, Qt::LeftButton, Qt::NoModifier, at);
  EXPECT_DOUBLE_EQ(av.zoom(), 1.0);
}

TEST(GuiMatching, OnlyThePredictionsInsideTheImageAreDrawn) {
  widgets::ImageViewModel m;
  m.image = QImage(200, 100, QImage::Format_RGB888);
  m.image.fill(Qt::darkGray);
  widgets::ImagePrediction in, out;
  in.x = 50;
  in.y = 50;
  out.x = 250;  // outside the image, inside the widget's margin
  out.y = 50;
  m.predictions = {in};
  widgets::ImageView v;
  v.resize(1000, 200);  // the image drawn 400 px wide in the middle: margins on both sides
  v.setModel(m);
  const QImage one = v.grab().toImage();
  m.predictions = {in, out};
  v.setModel(m);
  EXPECT_EQ(v.grab().toImage(), one);
}
