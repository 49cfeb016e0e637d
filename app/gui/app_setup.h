// Process-wide set-up for the GUI, shared by `monoscope` and the GUI tests, in the order that
// works headless on Debian 12 (docs/headless.md):
//   1. prepareGraphics(headless) before any window and before the QApplication;
//   2. create the QApplication;
//   3. pinAppearance() in headless runs, so screenshots are deterministic;
//   4. probeOpenGl() before making GL views, to fail with a clear message instead of a crash.
#pragma once

#include <QString>

class QApplication;

namespace monoscope::gui {

// Headless: multisampling off (VTK views grab black with it under the offscreen platform).
// Always: the default surface format VTK's Qt widget needs.
void prepareGraphics(bool headless);
// Fusion style, "DejaVu Sans" 9, the style's standard palette.
void pinAppearance(QApplication& app);
// True when an OpenGL context can be created; otherwise why says so, and what to do.
bool probeOpenGl(QString* why);

}  // namespace monoscope::gui
