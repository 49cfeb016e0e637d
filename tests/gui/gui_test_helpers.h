// What several GUI tests share: a small native log written by the test (a circle of odometry
// with ground truth and a landmark map), and a main window shown headless (never mapped).
#pragma once

#include <memory>
#include <string>

#include <QSize>

#include "main_window.h"
#include "monoscope/params.h"

namespace monoscope::test {

// The log: `frames` frames 0.1 s apart from `t0_s`, on a circle of radius 2 m (odometry 2.05 m,
// turning 2 % slower); `landmarks` landmarks (ids 1..) 2 m apart from x = `first_x_m`, at
// y = `landmark_y_m`, 1 m high. Written to `dir` as a native log; returns `dir`.
struct CircleLog {
  std::string name = "small";
  int frames = 60;
  double t0_s = 10.0;
  int landmarks = 4;
  double first_x_m = -3.0;
  double landmark_y_m = 3.5;
};
std::string writeCircleLog(const std::string& dir, const CircleLog& log = {});

// A window with the parameters `p` (no autosave; `keepLayout` keeps the layout with
// QSettings), headless, of `size`, shown but never mapped.
std::unique_ptr<gui::MainWindow> shownWindow(const ParamSet& p, QSize size, bool keepLayout = false);
// The same with the default parameters, 1100x720.
inline std::unique_ptr<gui::MainWindow> shownWindow(bool keepLayout = false) {
  return shownWindow(ParamSet(), QSize(1100, 720), keepLayout);
}

}  // namespace monoscope::test
