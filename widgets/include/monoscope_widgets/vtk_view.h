// Base of every VTK view: a QVTKOpenGLNativeWidget with one renderer whose scene is rebuilt
// and rendered through a Coalescer (many changes, one render). Subclasses implement
// rebuildScene() from the data they were given; they never render directly.
#pragma once

#include <QImage>
#include <QVTKOpenGLNativeWidget.h>
#include <vtkNew.h>
#include <vtkSmartPointer.h>

#include "monoscope_widgets/render_coalescer.h"

class vtkRenderer;
class vtkGenericOpenGLRenderWindow;

namespace monoscope::widgets {

class VtkView : public QVTKOpenGLNativeWidget {
  Q_OBJECT
 public:
  explicit VtkView(QWidget* parent = nullptr);
  ~VtkView() override;

  // Marks the scene stale and schedules one rebuild + render.
  void requestRender();
  // Rebuilds and renders now if anything is pending (before a screenshot).
  void flushRender();
  // Number of renders done so far (tests check coalescing).
  int renderCount() const { return coalescer_.runs(); }
  // The view's pixels (grabFramebuffer), after flushing pending work.
  QImage grabView();
  // False when the widget has no OpenGL context.
  bool hasGl() const { return isValid(); }

 protected:
  virtual void rebuildScene() = 0;
  // Layouts and camera fits depend on the size: rebuild on resize.
  void resizeEvent(QResizeEvent* e) override;
  vtkRenderer* renderer() const { return renderer_; }

 private:
  void doRender();
  vtkNew<vtkGenericOpenGLRenderWindow> window_;
  vtkNew<vtkRenderer> renderer_;
  Coalescer coalescer_;
};

}  // namespace monoscope::widgets
