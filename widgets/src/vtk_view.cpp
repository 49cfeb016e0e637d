#include "monoscope_widgets/vtk_view.h"

#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkRenderer.h>

namespace monoscope::widgets {

VtkView::VtkView(QWidget* parent)
    : QVTKOpenGLNativeWidget(parent), coalescer_([this] { doRender(); }, 0, this) {
  setRenderWindow(window_.Get());
  window_->AddRenderer(renderer_);
  renderer_->SetBackground(0.98, 0.98, 0.97);
}

VtkView::~VtkView() = default;

void VtkView::requestRender() { coalescer_.request(); }

void VtkView::resizeEvent(QResizeEvent* e) {
  QVTKOpenGLNativeWidget::resizeEvent(e);
  requestRender();
}

void VtkView::flushRender() { coalescer_.flush(); }

void VtkView::doRender() {
  rebuildScene();
  if (isValid()) renderWindow()->Render();
  update();
}

QImage VtkView::grabView() {
  flushRender();
  return grabFramebuffer();
}

}  // namespace monoscope::widgets
