#include "monoscope_widgets/motion_preview_view.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkPointData.h>
#include <vtkCellData.h>

namespace monoscope::widgets {

namespace {

void attach(vtkPolyData* pd, vtkActor* actor, vtkRenderer* ren) {
  vtkNew<vtkPolyDataMapper> m;
  m->SetInputData(pd);
  actor->SetMapper(m);
  ren->AddActor(actor);
}

// A "nice" grid spacing (1, 2, 5 x 10^k) giving about 4 to 10 lines over `extent`.
double niceStep(double extent) {
  const double raw = extent / 6.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

}  // namespace

MotionPreviewView::MotionPreviewView(QWidget* parent) : VtkView(parent) {
  attach(grid_, gridActor_, renderer());
  gridActor_->GetProperty()->SetColor(0.85, 0.85, 0.85);
  attach(ticks_, tickActor_, renderer());
  tickActor_->GetProperty()->SetColor(0.35, 0.55, 0.85);

  attach(cloud_, cloudActor_, renderer());
  cloudActor_->GetProperty()->SetColor(0.1, 0.2, 0.5);
  cloudActor_->GetProperty()->SetPointSize(3);
  attach(arrows_, arrowActor_, renderer());
  arrowActor_->GetProperty()->SetLineWidth(3);
  arrowActor_->GetProperty()->SetColor(0.12, 0.6, 0.24);
  attach(expectedArrow_, expectedActor_, renderer());
  expectedActor_->GetProperty()->SetLineWidth(3);
  expectedActor_->GetProperty()->SetColor(0.8, 0.15, 0.15);
  label_->GetTextProperty()->SetFontSize(14);
  label_->GetTextProperty()->SetColor(0.1, 0.1, 0.1);
  label_->SetDisplayPosition(8, 8);
  label_->GetTextProperty()->SetFontFamilyToArial();
  renderer()->AddActor2D(label_);
  renderer()->GetActiveCamera()->ParallelProjectionOn();
}

MotionPreviewView::~MotionPreviewView() = default;

void MotionPreviewView::setPreview(MotionPreview preview) {
  preview_ = std::move(preview);
  requestRender();
}

void MotionPreviewView::rebuildScene() {
  const auto& s = preview_.samples;
  // Bounds over the samples and both reference poses.
  double x0 = std::min(preview_.start.x, preview_.expected.x), x1 = std::max(preview_.start.x, preview_.expected.x);
  double y0 = std::min(preview_.start.y, preview_.expected.y), y1 = std::max(preview_.start.y, preview_.expected.y);
  for (const auto& p : s) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  const double extent = std::max({x1 - x0, y1 - y0, 0.2});
  const double tick = 0.04 * extent;

  vtkNew<vtkPoints> pts;
  vtkNew<vtkCellArray> verts;
  vtkNew<vtkPoints> tpts;
  vtkNew<vtkCellArray> lines;
  for (const auto& p : s) {
    const vtkIdType id = pts->InsertNextPoint(p.x, p.y, 0.0);
    verts->InsertNextCell(1, &id);
    const vtkIdType a = tpts->InsertNextPoint(p.x, p.y, 0.0);
    const vtkIdType b = tpts->InsertNextPoint(p.x + tick * p.forwardX(), p.y + tick * p.forwardY(), 0.0);
    const vtkIdType ids[2] = {a, b};
    lines->InsertNextCell(2, ids);
  }
  cloud_->SetPoints(pts);
  cloud_->SetVerts(verts);
  ticks_->SetPoints(tpts);
  ticks_->SetLines(lines);
  cloud_->Modified();
  ticks_->Modified();

  // Arrows: start (green) and the noise-free end pose (red).
  auto arrow = [&](const Pose2& p, vtkPolyData* out) {
    vtkNew<vtkPoints> apts;
    vtkNew<vtkCellArray> alines;
    const double L = 0.12 * extent, h = 0.035 * extent;
    const double fx = p.forwardX(), fy = p.forwardY();
    const double tipx = p.x + L * fx, tipy = p.y + L * fy;
    const vtkIdType o = apts->InsertNextPoint(p.x, p.y, 0.01);
    const vtkIdType t = apts->InsertNextPoint(tipx, tipy, 0.01);
    const vtkIdType l = apts->InsertNextPoint(tipx - h * fx - h * 0.6 * fy, tipy - h * fy + h * 0.6 * fx, 0.01);
    const vtkIdType r = apts->InsertNextPoint(tipx - h * fx + h * 0.6 * fy, tipy - h * fy - h * 0.6 * fx, 0.01);
    const vtkIdType seg[3][2] = {{o, t}, {t, l}, {t, r}};
    for (auto& sg : seg) alines->InsertNextCell(2, sg);
    out->SetPoints(apts);
    out->SetLines(alines);
    out->Modified();
  };
  arrow(preview_.start, arrows_);
  arrow(preview_.expected, expectedArrow_);

  // Grid.
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  const double half = 0.65 * extent + 0.15 * extent;
  const double step = niceStep(2 * half);
  vtkNew<vtkPoints> gpts;
  vtkNew<vtkCellArray> glines;
  for (double gx = std::ceil((cx - 2 * half) / step) * step; gx <= cx + 2 * half; gx += step) {
    const vtkIdType ids[2] = {gpts->InsertNextPoint(gx, cy - 2 * half, -0.01),
                              gpts->InsertNextPoint(gx, cy + 2 * half, -0.01)};
    glines->InsertNextCell(2, ids);
  }
  for (double gy = std::ceil((cy - 2 * half) / step) * step; gy <= cy + 2 * half; gy += step) {
    const vtkIdType ids[2] = {gpts->InsertNextPoint(cx - 2 * half, gy, -0.01),
                              gpts->InsertNextPoint(cx + 2 * half, gy, -0.01)};
    glines->InsertNextCell(2, ids);
  }
  grid_->SetPoints(gpts);
  grid_->SetLines(glines);
  grid_->Modified();

  char text[160];
  std::snprintf(text, sizeof text, "%s  %zu samples   grid %.3g m", preview_.model.c_str(),
                s.size(), step);
  label_->SetInput(text);

  // Fixed camera, fitted to the data: deterministic for the same preview.
  vtkCamera* cam = renderer()->GetActiveCamera();
  cam->SetFocalPoint(cx, cy, 0);
  cam->SetPosition(cx, cy, 10);
  cam->SetViewUp(0, 1, 0);
  const double aspect = height() > 0 ? double(width()) / double(height()) : 1.0;
  cam->SetParallelScale(std::max(half, half / std::max(aspect, 1e-3)));
  renderer()->ResetCameraClippingRange();
}

}  // namespace monoscope::widgets
