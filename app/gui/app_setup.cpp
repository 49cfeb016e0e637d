#include "app_setup.h"

#include <QApplication>
#include <QFont>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QStyle>
#include <QStyleFactory>
#include <QSurfaceFormat>
#include <QVTKOpenGLNativeWidget.h>
#include <vtkOpenGLRenderWindow.h>

namespace monoscope::gui {

void prepareGraphics(bool headless) {
  if (headless) vtkOpenGLRenderWindow::SetGlobalMaximumNumberOfMultiSamples(0);
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
}

void pinAppearance(QApplication& app) {
  app.setStyle(QStyleFactory::create("Fusion"));
  QFont f("DejaVu Sans", 9);
  f.setStyleHint(QFont::SansSerif);
  app.setFont(f);
  app.setPalette(app.style()->standardPalette());
}

bool probeOpenGl(QString* why) {
  QOpenGLContext ctx;
  ctx.setFormat(QSurfaceFormat::defaultFormat());
  if (!ctx.create()) {
    if (why)
      *why = "no OpenGL context could be created (the VTK views need an X server with GLX; "
             "headless, run under: xvfb-run -a -s \"-screen 0 1280x1024x24\" monoscope ...)";
    return false;
  }
  QOffscreenSurface surface;
  surface.setFormat(ctx.format());
  surface.create();
  if (!surface.isValid() || !ctx.makeCurrent(&surface)) {
    if (why) *why = "an OpenGL context was created but cannot be made current";
    return false;
  }
  ctx.doneCurrent();
  return true;
}

}  // namespace monoscope::gui
