#include "gui_test_helpers.h"

#include <cmath>

#include <QApplication>

#include "monoscope/dataset.h"

namespace monoscope::test {

std::string writeCircleLog(const std::string& dir, const CircleLog& log) {
  MemoryDataset d;
  d.info_.name = log.name;
  d.info_.format = "memory";
  for (int k = 0; k < log.frames; ++k) {
    Frame f;
    f.t = log.t0_s + 0.1 * k;
    const double a = 0.05 * k;
    f.ground_truth = Pose2(2 * std::cos(a), 2 * std::sin(a), wrapTwoPi(a));
    f.odometry = Pose2(2.05 * std::cos(0.98 * a), 2.05 * std::sin(0.98 * a), wrapTwoPi(0.98 * a));
    d.frames.push_back(f);
  }
  LandmarkMap map;
  for (int i = 0; i < log.landmarks; ++i) {
    Landmark l;
    l.id = i + 1;
    l.position = Eigen::Vector3d(log.first_x_m + 2 * i, log.landmark_y_m, 1.0);
    map.landmarks.push_back(l);
  }
  d.landmark_map = map;
  d.finalize();
  writeNativeLog(d, dir);
  return dir;
}

std::unique_ptr<gui::MainWindow> shownWindow(const ParamSet& p, QSize size, bool keepLayout) {
  auto w = std::make_unique<gui::MainWindow>(p, QString(), keepLayout);
  w->setHeadless(true);
  w->resize(size);
  w->setAttribute(Qt::WA_DontShowOnScreen);
  w->show();
  for (int i = 0; i < 5; ++i) QApplication::processEvents(QEventLoop::AllEvents, 10);
  return w;
}

}  // namespace monoscope::test
