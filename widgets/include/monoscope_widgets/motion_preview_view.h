// The motion-model preview: the cloud of poses sampled from the current model for one
// odometry step (core's MotionPreview), each drawn as a point with a short heading tick, plus
// the start pose and the noise-free end pose as arrows. A 2-D top view, metres, +y up.
#pragma once

#include "monoscope/preview.h"
#include "monoscope_widgets/vtk_view.h"

class vtkActor;
class vtkPolyData;
class vtkTextActor;

namespace monoscope::widgets {

class MotionPreviewView : public VtkView {
  Q_OBJECT
 public:
  explicit MotionPreviewView(QWidget* parent = nullptr);
  ~MotionPreviewView() override;

  void setPreview(MotionPreview preview);
  const MotionPreview& preview() const { return preview_; }

 protected:
  void rebuildScene() override;

 private:
  MotionPreview preview_;
  vtkNew<vtkPolyData> cloud_, ticks_, arrows_, expectedArrow_, grid_;
  vtkNew<vtkActor> cloudActor_, tickActor_, arrowActor_, expectedActor_, gridActor_;
  vtkNew<vtkTextActor> label_;
};

}  // namespace monoscope::widgets
