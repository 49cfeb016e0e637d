// The tool on the demo log (the simulator's, generated once into the test cache: the GUI
// tests run with XDG_CACHE_HOME inside the build folder, tests/gui/CMakeLists.txt), with
// session_estimator=mcl (slam for the landmark histogram):
//  * screenshot baselines of every view and of the window at a fixed frame;
//  * the headless command line gives the same window as the in-process one;
//  * stepping forward then back gives pixel-identical views (re-run from a snapshot);
//  * seeking far; a motion alpha changed through the panel changes the particle histogram,
//    and setting it back (or loading the saved parameters) restores it exactly.
// Regenerate the baselines with MONOSCOPE_UPDATE_BASELINES=1 (docs/headless.md).
#include <algorithm>
#include <cmath>

#include <QApplication>
#include <QComboBox>
#include <QFile>
#include <QLabel>
#include <QTest>
#include <gtest/gtest.h>

#include "gui_test_helpers.h"
#include "image_compare.h"
#include "main_window.h"
#include "monoscope/estimators.h"
#include "monoscope/slam.h"
#include "monoscope_widgets/assignment_view.h"
#include "monoscope_widgets/chart_views.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/map_view.h"
#include "monoscope_widgets/param_panel.h"
#include "monoscope_widgets/timeline.h"
#include "test_support.h"

using namespace monoscope;
using monoscope::gui::MainWindow;

namespace {

constexpr int kW = 1280, kH = 860;  // wider than the other tests': the views are grabbed too
constexpr long kFrame = 40;
// As the other baselines: deterministic grabs, up to 0.05 % of the pixels may differ.
constexpr double kTolerance = 0.0005;

ParamSet demoParams(const std::string& estimator) {
  ParamSet p;
  p.setOrThrow("session_estimator", estimator);
  return p;
}

std::unique_ptr<MainWindow> demoWindow(const ParamSet& p) {
  auto w = test::shownWindow(p, QSize(kW, kH));
  w->openDemo();
  w->waitIdle();
  EXPECT_TRUE(w->dataset()) << w->lastError().toStdString();
  return w;
}

// Exact equality: no channel of any pixel differs.
bool identical(const QImage& a, const QImage& b) {
  const auto d = test::compareImages(a, b, 0);
  return d.sizeMatches && d.fractionDifferent == 0.0;
}

const QStringList kMclViews = {"image", "assignment", "particles", "map", "correction"};

}  // namespace

TEST(GuiDemo, ViewsAtAFixedFrameMatchBaselines) {
  auto w = demoWindow(demoParams("mcl"));
  ASSERT_TRUE(w->dataset());
  w->seek(kFrame);
  w->waitIdle();
  ASSERT_TRUE(w->result());
  ASSERT_EQ(w->result()->frame, static_cast<std::size_t>(kFrame));
  ASSERT_TRUE(dynamic_cast<const MclSessionResult*>(w->result().get()));
  // Until MCL's camera path fills its camera fields the assignment view is empty on the demo
  // (its baseline then shows the empty matrix; test_result_adapters covers a filled one).
  std::cerr << "assignment on the demo at frame " << kFrame << ": "
            << w->assignmentView()->model().cost.size() << " rows\n";
  QString msg;
  // The window first: grabbing a view makes its tab current (as --view does in a fresh run).
  EXPECT_TRUE(test::matchesBaseline(w->grabView("window"), "demo_window", kTolerance, &msg)) << msg.toStdString();
  for (const QString& v : kMclViews)
    EXPECT_TRUE(test::matchesBaseline(w->grabView(v), "demo_" + v, kTolerance, &msg)) << msg.toStdString();
  w->mapView()->set3d(true);  // View > Map in 3-D
  EXPECT_TRUE(test::matchesBaseline(w->grabView("map"), "demo_map_3d", kTolerance, &msg)) << msg.toStdString();
}

TEST(GuiDemo, LandmarkHistogramWithSlamMatchesBaseline) {
  auto w = demoWindow(demoParams("slam"));
  ASSERT_TRUE(w->dataset());
  w->seek(kFrame);
  w->waitIdle();
  ASSERT_TRUE(w->result()) << w->lastError().toStdString();
  EXPECT_FALSE(w->depthView()->model().depths_m.empty()) << "no landmark candidate at frame " << kFrame;
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(w->grabView("landmark-histogram"), "demo_landmark-histogram", kTolerance, &msg))
      << msg.toStdString();
}

// SLAM with islands on the demo: the islands tab charts every island and names the frame's best
// one (the frame result's); without islands (MCL above) the tab says there are none.
TEST(GuiDemo, IslandsViewWithSlamIslandsMatchesBaseline) {
  ParamSet p = demoParams("slam");
  p.setOrThrow("slam_islands", 4.0);
  auto w = demoWindow(p);
  ASSERT_TRUE(w->dataset());
  w->seek(kFrame);
  w->waitIdle();
  const auto* r = dynamic_cast<const SlamFrameResult*>(w->result().get());
  ASSERT_TRUE(r) << w->lastError().toStdString();
  ASSERT_EQ(r->island_log_evidence.size(), 4u);
  const auto& m = w->islandView()->model();
  std::size_t panel0 = 0;
  for (const auto& s : m.series) {
    if (s.panel != 0) continue;
    ++panel0;
    EXPECT_EQ(s.t.size(), static_cast<std::size_t>(kFrame + 1)) << s.name;  // every frame
  }
  EXPECT_EQ(panel0, 4u);
  const std::string want = "best particle in " + std::to_string(r->best_island) + ",";
  EXPECT_NE(m.title.find(want), std::string::npos) << m.title;
  std::cerr << "islands at frame " << kFrame << ": " << m.title << "\n";
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(w->grabView("islands"), "demo_islands", kTolerance, &msg))
      << msg.toStdString();
  auto mcl = demoWindow(demoParams("mcl"));
  mcl->seek(5);
  mcl->waitIdle();
  EXPECT_TRUE(mcl->islandView()->model().series.empty());
}

// The landmark-histogram view shows the candidate picked in its box, frame after frame, and
// says so when that candidate is no longer one.
TEST(GuiDemo, SelectedCandidateIsFollowedAcrossFrames) {
  auto w = demoWindow(demoParams("slam"));
  ASSERT_TRUE(w->dataset());
  w->seek(kFrame);
  w->waitIdle();
  QComboBox* box = w->candidateBox();
  ASSERT_GE(box->count(), 2) << "no live candidate at frame " << kFrame;
  EXPECT_EQ(box->itemData(0).toInt(), -1);  // automatic
  // Pick the last-listed live candidate through the box, as a user would.
  const int id = box->itemData(box->count() - 1).toInt();
  box->setCurrentIndex(box->count() - 1);
  emit box->activated(box->count() - 1);
  const std::string want = "candidate " + std::to_string(id);
  EXPECT_EQ(w->depthView()->model().title.rfind(want, 0), 0u) << w->depthView()->model().title;
  // It stays selected while stepping on, until it converts or is dropped (the title says so).
  bool gone = false;
  for (long k = kFrame + 1; k < kFrame + 40 && !gone; ++k) {
    w->seek(k);
    w->waitIdle();
    const auto& m = w->depthView()->model();
    ASSERT_EQ(m.title.rfind(want, 0), 0u) << "frame " << k << ": " << m.title;
    EXPECT_EQ(box->currentData().toInt(), id);
    gone = m.depths_m.empty();
    if (gone) {
      EXPECT_NE(m.title.find(m.converted ? "converted into a landmark" : "no longer a candidate"),
                std::string::npos) << m.title;
    }
  }
  std::cerr << "candidate " << id << (gone ? " left the candidate list" : " still a candidate")
            << " within 40 frames\n";
  // Back to automatic.
  w->selectCandidate(-1);
  EXPECT_EQ(box->currentData().toInt(), -1);
}

TEST(GuiDemo, HeadlessCommandGivesTheSameWindow) {
  const std::string out = test::tempDir("shot");
  const auto r = test::runCommand(std::string(MONOSCOPE_GUI_PATH) +
                                  " --offscreen --demo --set session_estimator=mcl --frame " +
                                  std::to_string(kFrame) + " --view window --size " + std::to_string(kW) +
                                  "x" + std::to_string(kH) + " --screenshot " + out + "/w.png");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(QImage(QString::fromStdString(out + "/w.png")), "demo_window", kTolerance, &msg))
      << msg.toStdString();
}

TEST(GuiDemo, StepForwardThenBackGivesIdenticalViews) {
  // One cached result: going back re-runs from a snapshot instead of reusing the result.
  ParamSet p = demoParams("mcl");
  p.setOrThrow("session_cached_results", 1.0);
  auto w = demoWindow(p);
  ASSERT_TRUE(w->dataset());
  constexpr long k = 23;  // k - 3 = 20 is past the snapshot at 10
  w->seek(k - 4);
  w->waitIdle();
  auto step = [&](Qt::Key key) {
    QTest::keyClick(w->timeline(), key);
    w->waitIdle();
  };
  step(Qt::Key_Right);
  ASSERT_EQ(w->result()->frame, static_cast<std::size_t>(k - 3));
  std::vector<QImage> forward;
  for (const QString& v : kMclViews) forward.push_back(w->grabView(v));
  const QImage forwardWindow = w->grabView("window");
  for (int i = 0; i < 3; ++i) step(Qt::Key_Right);
  ASSERT_EQ(w->result()->frame, static_cast<std::size_t>(k));
  EXPECT_FALSE(identical(w->grabView("particles"), forward[2])) << "frame k looks like frame k-3";
  for (int i = 0; i < 3; ++i) step(Qt::Key_Left);
  ASSERT_EQ(w->result()->frame, static_cast<std::size_t>(k - 3));
  for (int i = 0; i < kMclViews.size(); ++i)
    EXPECT_TRUE(identical(w->grabView(kMclViews[i]), forward[static_cast<std::size_t>(i)])) << kMclViews[i].toStdString();
  EXPECT_TRUE(identical(w->grabView("window"), forwardWindow));
}

TEST(GuiDemo, SeekFarShowsThatFrameEverywhere) {
  auto w = demoWindow(demoParams("mcl"));
  ASSERT_TRUE(w->dataset());
  const long last = static_cast<long>(w->dataset()->size()) - 1;
  QTest::keyClick(w->timeline(), Qt::Key_End);
  w->waitIdle();
  ASSERT_TRUE(w->result());
  EXPECT_EQ(w->result()->frame, static_cast<std::size_t>(last));
  EXPECT_EQ(w->timeline()->current(), last);
  const auto* info = w->timeline()->findChild<QLabel*>("info");
  ASSERT_TRUE(info);
  EXPECT_TRUE(info->text().startsWith(QString("frame %1 / %1").arg(last))) << info->text().toStdString();
  EXPECT_EQ(w->mapView()->model().trajectories.at(0).poses.size(), static_cast<std::size_t>(last + 1));
  EXPECT_EQ(w->particleView()->model().current_frame, last);
  EXPECT_EQ(w->particleView()->model().neff_fraction.size(), static_cast<std::size_t>(last + 1));
  // And back to a middle frame: the map's track is cut there again.
  w->seek(last / 2);
  w->waitIdle();
  EXPECT_EQ(w->mapView()->model().trajectories.at(0).poses.size(), static_cast<std::size_t>(last / 2 + 1));
}

TEST(GuiDemo, MotionAlphaChangesTheParticlesAndSettingItBackRestoresThem) {
  auto w = demoWindow(demoParams("mcl"));
  ASSERT_TRUE(w->dataset());
  w->setRerunFromStart(true);
  w->seek(kFrame);
  w->waitIdle();
  const QImage original = w->grabView("particles");
  const auto originalParticles = w->particleView()->model().particles;
  const std::string was = QString::number(w->params().real("alpha_rot"), 'g', 17).toStdString();
  std::string why;
  ASSERT_TRUE(w->paramPanel()->setValue("alpha_rot", "0.5", &why)) << why;
  w->waitIdle();
  ASSERT_EQ(w->result()->frame, static_cast<std::size_t>(kFrame));
  const QImage changed = w->grabView("particles");
  EXPECT_GT(test::compareImages(changed, original).fractionDifferent, 0.001);
  EXPECT_NE(w->particleView()->model().particles, originalParticles);
  // Save the changed parameters, set the old value back: the original histogram, exactly.
  const std::string file = test::tempDir("params") + "/p.json";
  QString err;
  ASSERT_TRUE(w->saveParams(QString::fromStdString(file), &err)) << err.toStdString();
  EXPECT_FALSE(w->paramsModified());
  ASSERT_TRUE(w->paramPanel()->setValue("alpha_rot", was, &why)) << why;
  w->waitIdle();
  EXPECT_TRUE(w->paramsModified());
  EXPECT_TRUE(identical(w->grabView("particles"), original));
  EXPECT_EQ(w->particleView()->model().particles, originalParticles);
  // Loading the saved file brings the changed run back, and clears the modified indicator.
  ASSERT_TRUE(w->loadParams(QString::fromStdString(file), &err)) << err.toStdString();
  w->waitIdle();
  EXPECT_FALSE(w->paramsModified());
  EXPECT_FALSE(w->windowTitle().contains("modified"));
  EXPECT_DOUBLE_EQ(w->params().real("alpha_rot"), 0.5);
  EXPECT_TRUE(identical(w->grabView("particles"), changed));
}

// The demo opened with the default estimator (the replay, which shows no particles) runs MCL.
TEST(GuiDemo, TheDemosDefaultEstimatorShowsParticles) {
  auto w = demoWindow(ParamSet());
  ASSERT_TRUE(w->dataset());
  EXPECT_EQ(w->params().choice("session_estimator"), "mcl");
  ASSERT_TRUE(w->result());
  EXPECT_FALSE(w->particleView()->model().particles.empty());
}

// Exports write what the session estimated: SLAM's map (not the log's), metrics with timings.
TEST(GuiDemo, SlamExportsTheEstimatedMapAndTimedMetrics) {
  auto w = demoWindow(demoParams("slam"));
  ASSERT_TRUE(w->dataset());
  w->seek(kFrame);
  w->waitIdle();
  ASSERT_TRUE(w->result());
  const auto est = w->result()->estimatedMap();
  ASSERT_TRUE(est);
  ASSERT_FALSE(est->empty());
  const std::string out = test::tempDir("export");
  QString err;
  ASSERT_TRUE(w->exportData("map", QString::fromStdString(out + "/map.txt"), &err)) << err.toStdString();
  const LandmarkMap written = LandmarkMap::read(out + "/map.txt");
  ASSERT_EQ(written.size(), est->size());
  for (const auto& l : *est) {
    const Landmark* x = written.find(l.id);
    ASSERT_TRUE(x) << l.id;
    EXPECT_NEAR((x->position - l.position).norm(), 0.0, 1e-6);
  }
  EXPECT_NE(written.size(), w->dataset()->landmarks() ? w->dataset()->landmarks()->size() : 0u);
  ASSERT_TRUE(w->exportData("metrics", QString::fromStdString(out + "/m.csv"), &err)) << err.toStdString();
  const std::string csv = test::readFile(out + "/m.csv");
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_NE(header.find("time_"), std::string::npos) << header;
  EXPECT_NE(header.find("_ms"), std::string::npos) << header;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), kFrame + 2);
  EXPECT_TRUE(QFile::exists(QString::fromStdString(out + "/m.csv.params.json")));
  EXPECT_TRUE(QFile::exists(QString::fromStdString(out + "/map.txt.params.json")));
}

// Views with nothing to show say what is missing.
TEST(GuiDemo, EmptyStatesSayWhatIsMissing) {
  auto w = demoWindow(demoParams("mcl"));
  ASSERT_TRUE(w->dataset());
  EXPECT_NE(w->depthView()->model().empty_message.find("SLAM"), std::string::npos)
      << w->depthView()->model().empty_message;
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(w->grabView("landmark-histogram"), "demo_landmark-histogram_mcl", kTolerance, &msg))
      << msg.toStdString();
}

// The Plots dock: any per-frame quantity over time, the cursor at the current frame, a click
// seeks there; its baseline.
TEST(GuiDemo, PlotsDockChartsAnyMetricAndClickSeeks) {
  auto w = demoWindow(demoParams("mcl"));
  ASSERT_TRUE(w->dataset());
  w->seek(kFrame);
  w->waitIdle();
  QComboBox* choice = w->seriesChoice();
  ASSERT_TRUE(choice);
  EXPECT_GE(choice->findText("position error [m]"), 0);
  EXPECT_GE(choice->findText("neff_ratio"), 0);
  bool timing = false;
  for (int i = 0; i < choice->count(); ++i) timing = timing || choice->itemText(i).startsWith("time: ");
  EXPECT_TRUE(timing);
  choice->setCurrentIndex(choice->findText("position error [m]"));
  emit choice->activated(choice->currentIndex());
  const auto& m = w->seriesView()->model();
  ASSERT_EQ(m.series.size(), 1u);
  EXPECT_EQ(m.series[0].t.size(), static_cast<std::size_t>(kFrame + 1));
  EXPECT_TRUE(m.has_cursor);
  QString msg;
  EXPECT_TRUE(test::matchesBaseline(w->grabView("series", QSize(700, 300)), "demo_series", kTolerance, &msg))
      << msg.toStdString();
  // Click at the time of frame 10.
  auto* v = w->seriesView();
  const double t10 = w->dataset()->frame(10).t - w->dataset()->frame(0).t + 1e-3;
  int x = -1;
  for (int px = 0; px < v->width(); ++px)
    if (std::isfinite(v->timeAt(QPoint(px, v->height() / 2))) && v->timeAt(QPoint(px, v->height() / 2)) >= t10) {
      x = px;
      break;
    }
  ASSERT_GE(x, 0);
  QTest::mouseClick(v, Qt::LeftButton, {}, QPoint(x, v->height() / 2));
  w->waitIdle();
  EXPECT_NEAR(static_cast<double>(w->result()->frame), 10.0, 1.0);
}

// Closing a window whose Plots dock was shown (a VTK chart in a dock), then opening another:
// this crashed (a timer fired on freed memory) until the window deleted its docks first.
TEST(GuiDemo, AWindowClosedAfterShowingEveryViewLeavesNothingBehind) {
  for (int i = 0; i < 2; ++i) {
    ParamSet p = demoParams("mcl");
    p.setOrThrow("session_prefetch", "false");
    auto w = demoWindow(p);
    ASSERT_TRUE(w->dataset());
    w->seek(20);
    w->waitIdle();
    for (const QString& v : MainWindow::viewNames()) EXPECT_FALSE(w->grabView(v).isNull()) << v.toStdString();
  }
  auto last = demoWindow(demoParams("mcl"));
  EXPECT_TRUE(last->dataset());
}
