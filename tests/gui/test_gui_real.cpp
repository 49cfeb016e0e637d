// Every view on real data against baselines (docs/headless.md): a frame of MRCLAM SLAM (dataset
// 6, robot 2, eval/slam_mrclam.json) and a frame of camera SLAM on KITTI (sequence 90, odometry
// synthesised from the truth, the car parameters of docs/real-images.md). Each skips with a
// message naming the folder where the shared data is absent. The background prefetch is off:
// the session computes only up to the frame shown.
#include <QApplication>
#include <QDir>
#include <QLabel>
#include <QStatusBar>
#include <gtest/gtest.h>

#include "gui_test_helpers.h"
#include "image_compare.h"
#include "main_window.h"
#include "monoscope_widgets/assignment_view.h"
#include "monoscope_widgets/image_view.h"
#include "monoscope_widgets/map_view.h"
#include "test_support.h"

using namespace monoscope;
using monoscope::gui::MainWindow;

namespace {

constexpr int kW = 1280, kH = 860;
constexpr double kTolerance = 0.0005;  // as the demo's baselines

std::unique_ptr<MainWindow> openAt(const ParamSet& p, const std::string& path, long frame) {
  auto w = test::shownWindow(p, QSize(kW, kH));
  w->openPath(QString::fromStdString(path));
  w->waitIdle();
  EXPECT_TRUE(w->dataset()) << w->lastError().toStdString();
  if (!w->dataset()) return w;
  w->seek(frame);
  w->waitIdle();
  EXPECT_TRUE(w->result()) << w->lastError().toStdString();
  if (w->result()) {
    EXPECT_EQ(w->result()->frame, static_cast<std::size_t>(frame));
  }
  return w;
}

// The window, then every view (grabbing a view makes its tab current, as --view does). The
// status line may name the log's folder (a reader's warning), which depends on where the
// checkout is: that part reads <shared> in the baselines.
void expectEveryViewMatches(MainWindow& w, const QString& prefix) {
  const QString dir = QString::fromStdString(test::sharedDataDir());
  for (const QString& d : {dir, QDir(dir).canonicalPath(), QDir(dir).absolutePath()})
    for (QLabel* l : w.statusBar()->findChildren<QLabel*>())
      if (!d.isEmpty() && l->text().contains(d)) l->setText(l->text().replace(d, "<shared>"));
  QString msg;
  for (const QString& v : MainWindow::viewNames())
    EXPECT_TRUE(test::matchesBaseline(w.grabView(v), prefix + "_" + v, kTolerance, &msg)) << msg.toStdString();
}

}  // namespace

TEST(GuiReal, MrclamSlamFrameEveryViewMatchesBaselines) {
  MONOSCOPE_REQUIRE_SHARED_DATA("mrclam/MRCLAM_Dataset6");
  ParamSet p;
  p.load(test::sourceDir() + "/eval/slam_mrclam.json");
  p.setOrThrow("session_estimator", "slam");
  p.setOrThrow("session_prefetch", "false");
  p.setOrThrow("data_robot", 2.0);
  constexpr long kFrame = 1500;  // of 6124: 13 landmarks, 225.8 s into the run
  auto w = openAt(p, test::sharedDataDir() + "/mrclam/MRCLAM_Dataset6", kFrame);
  ASSERT_TRUE(w->result());
  // The estimated map over the true one, each estimate joined to its true landmark.
  const auto& m = w->mapView()->model();
  ASSERT_FALSE(m.landmarks.empty());
  EXPECT_FALSE(m.true_landmarks.empty());
  for (const auto& l : m.landmarks) {
    EXPECT_TRUE(l.has_truth) << "landmark " << l.id;
    EXPECT_TRUE(l.truth_by_id) << "MRCLAM SLAM keeps the barcodes' ids";
    EXPECT_EQ(l.truth_id, l.id);
  }
  expectEveryViewMatches(*w, "mrclam_slam");
}

TEST(GuiReal, KittiCameraSlamFrameEveryViewMatchesBaselines) {
  MONOSCOPE_REQUIRE_SHARED_DATA("kitti/dataset/sequences/90");
  // The run of docs/real-images.md at seed 1, as its --set options.
  ParamSet p;
  for (const char* set : {"session_estimator=slam", "session_prefetch=false", "data_odometry_from_truth=true",
                          "sim_turn_scale=0.97", "slam_hyp_min_depth=3", "slam_hyp_max_depth=60",
                          "odometry_correction=true", "seed=1"}) {
    std::string why;
    ASSERT_TRUE(p.applyOverride(set, &why)) << why;
  }
  constexpr long kFrame = 25;
  auto w = openAt(p, test::sharedDataDir() + "/kitti/dataset/sequences/90", kFrame);
  ASSERT_TRUE(w->result());
  // Real SURF keypoints in the image and the real cost matrix.
  EXPECT_GT(w->imageView()->model().features.size(), 100u);
  EXPECT_FALSE(w->assignmentView()->model().cost.empty());
  EXPECT_FALSE(w->mapView()->model().landmarks.empty());
  expectEveryViewMatches(*w, "kitti_slam");
}
