// main() of every GUI test binary: the headless set-up in the order that works on Debian 12
// (docs/headless.md), then GoogleTest.
#include <iostream>

#include <QApplication>
#include <QOpenGLContext>
#include <QOpenGLFunctions>
#include <QOffscreenSurface>
#include <QStandardPaths>
#include <gtest/gtest.h>

#include "app_setup.h"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // Listing tests (ctest's discovery) needs no display.
  if (::testing::GTEST_FLAG(list_tests)) return RUN_ALL_TESTS();
  QStandardPaths::setTestModeEnabled(true);
  // xcb under Xvfb, windows never mapped (Qt::WA_DontShowOnScreen, see shownWindow in the
  // tests): Qt's offscreen platform loses VTK's blended geometry (text, translucency).
  qputenv("QT_SCALE_FACTOR", "1");
  monoscope::gui::prepareGraphics(/*headless=*/true);
  QApplication app(argc, argv);
  monoscope::gui::pinAppearance(app);
  QString why;
  if (!monoscope::gui::probeOpenGl(&why)) {
    std::cerr << "GUI tests: " << why.toStdString() << "\n";
    return 1;
  }
  {
    QOpenGLContext ctx;
    QOffscreenSurface s;
    s.create();
    if (ctx.create() && ctx.makeCurrent(&s)) {
      const auto* r = ctx.functions()->glGetString(GL_RENDERER);
      std::cerr << "GL_RENDERER: " << (r ? reinterpret_cast<const char*>(r) : "?") << "\n";
      ctx.doneCurrent();
    }
  }
  return RUN_ALL_TESTS();
}
