#include "monoscope_widgets/map_view.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>

namespace monoscope::widgets {

std::vector<Eigen::Vector2d> covarianceEllipse(const Eigen::Vector2d& c, const Eigen::Matrix2d& C,
                                               double k, int n) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(0.5 * (C + C.transpose()));
  const Eigen::Vector2d ev = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const Eigen::Matrix2d V = es.eigenvectors();
  std::vector<Eigen::Vector2d> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    out.push_back(c + k * (V.col(0) * ev(0) * std::cos(a) + V.col(1) * ev(1) * std::sin(a)));
  }
  return out;
}

namespace {
vtkActor* attach(vtkPolyData* pd, vtkActor* actor, vtkRenderer* ren) {
  vtkNew<vtkPolyDataMapper> m;
  m->SetInputData(pd);
  m->SetColorModeToDirectScalars();  // unsigned-char RGB cell data are colours, not values
  m->SetScalarModeToUseCellData();
  actor->SetMapper(m);
  ren->AddActor(actor);
  return actor;
}

// Polyline cells with one colour per cell.
struct Lines {
  vtkNew<vtkPoints> pts;
  vtkNew<vtkCellArray> cells;
  vtkNew<vtkUnsignedCharArray> colors;
  Lines() { colors->SetNumberOfComponents(3); }
  void add(const std::vector<Eigen::Vector3d>& p, unsigned char r, unsigned char g,
           unsigned char b, bool closed = false) {
    if (p.size() < 2) return;
    std::vector<vtkIdType> ids;
    for (const auto& q : p) ids.push_back(pts->InsertNextPoint(q.x(), q.y(), q.z()));
    if (closed) ids.push_back(ids.front());
    cells->InsertNextCell(static_cast<vtkIdType>(ids.size()), ids.data());
    const unsigned char c[3] = {r, g, b};
    colors->InsertNextTypedTuple(c);
  }
  void into(vtkPolyData* pd) {
    pd->SetPoints(pts);
    pd->SetLines(cells);
    pd->GetCellData()->SetScalars(colors);
    pd->Modified();
  }
};
}  // namespace

MapView::MapView(QWidget* parent) : VtkView(parent) {
  attach(trajectories_, trajectoryActor_, renderer())->GetProperty()->SetLineWidth(2);
  attach(ellipses_, ellipseActor_, renderer())->GetProperty()->SetLineWidth(1.5);
  attach(particles_, particleActor_, renderer())->GetProperty()->SetPointSize(2);
  attach(landmarks_, landmarkActor_, renderer())->GetProperty()->SetPointSize(7);
  attach(candidates_, candidateActor_, renderer())->GetProperty()->SetColor(0.9, 0.5, 0.1);
  attach(refined_, refinedActor_, renderer())->GetProperty()->SetPointSize(4);
  refinedActor_->GetProperty()->SetColor(0.0, 0.6, 0.6);
  attach(smoothed_, smoothedActor_, renderer())->GetProperty()->SetPointSize(4);
  smoothedActor_->GetProperty()->SetColor(0.55, 0.25, 0.7);
  attach(estimate_, estimateActor_, renderer())->GetProperty()->SetLineWidth(3);
  estimateActor_->GetProperty()->SetColor(0.8, 0.1, 0.1);
  renderer()->GetActiveCamera()->ParallelProjectionOn();
}

MapView::~MapView() = default;

void MapView::setModel(MapModel m) {
  model_ = std::move(m);
  requestRender();
}

void MapView::set3d(bool on) {
  threeD_ = on;
  requestRender();
}

void MapView::rebuildScene() {
  const auto& m = model_;
  // Bounds.
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  auto grow = [&](double x, double y) {
    x0 = std::min(x0, x); x1 = std::max(x1, x);
    y0 = std::min(y0, y); y1 = std::max(y1, y);
  };
  if (m.bounds.size() == 4) {
    x0 = m.bounds[0]; x1 = m.bounds[1]; y0 = m.bounds[2]; y1 = m.bounds[3];
  } else {
    for (const auto& p : m.particles) grow(p.x, p.y);
    for (const auto& l : m.landmarks) grow(l.position.x(), l.position.y());
    for (const auto& t : m.trajectories)
      for (const auto& p : t.poses) grow(p.x, p.y);
    if (m.has_estimate) grow(m.estimate.x, m.estimate.y);
    if (x0 > x1) { x0 = -1; x1 = 1; y0 = -1; y1 = 1; }
  }
  const double extent = std::max({x1 - x0, y1 - y0, 0.5});
  const double tick = 0.015 * extent;

  {  // Particles: points with a heading tick, shaded by weight.
    vtkNew<vtkPoints> pts;
    vtkNew<vtkCellArray> verts, lines;
    vtkNew<vtkUnsignedCharArray> colors;
    colors->SetNumberOfComponents(3);
    double wmax = 0;
    for (double w : m.weights) wmax = std::max(wmax, w);
    for (std::size_t i = 0; i < m.particles.size(); ++i) {
      const auto& p = m.particles[i];
      const double w = (wmax > 0 && i < m.weights.size()) ? m.weights[i] / wmax : 1.0;
      const unsigned char shade = static_cast<unsigned char>(200 - 170 * std::sqrt(std::clamp(w, 0.0, 1.0)));
      const vtkIdType a = pts->InsertNextPoint(p.x, p.y, 0.0);
      const vtkIdType b = pts->InsertNextPoint(p.x + tick * p.forwardX(), p.y + tick * p.forwardY(), 0.0);
      verts->InsertNextCell(1, &a);
      const vtkIdType seg[2] = {a, b};
      lines->InsertNextCell(2, seg);
      const unsigned char c[3] = {shade, shade, 255};
      colors->InsertNextTypedTuple(c);
      colors->InsertNextTypedTuple(c);
    }
    particles_->SetPoints(pts);
    particles_->SetVerts(verts);
    particles_->SetLines(lines);
    particles_->GetCellData()->SetScalars(colors);
    particles_->Modified();
  }
  {  // Landmarks and their ellipses.
    vtkNew<vtkPoints> pts;
    vtkNew<vtkCellArray> verts;
    vtkNew<vtkUnsignedCharArray> colors;
    colors->SetNumberOfComponents(3);
    Lines ell;
    for (const auto& l : m.landmarks) {
      const double z = threeD_ ? l.position.z() : 0.0;
      const vtkIdType id = pts->InsertNextPoint(l.position.x(), l.position.y(), z);
      verts->InsertNextCell(1, &id);
      const unsigned char c[3] = {static_cast<unsigned char>(l.matched ? 220 : 40),
                                  static_cast<unsigned char>(l.matched ? 60 : 40),
                                  static_cast<unsigned char>(l.matched ? 40 : 40)};
      colors->InsertNextTypedTuple(c);
      const Eigen::Matrix2d C = l.covariance.topLeftCorner<2, 2>();
      if (C.trace() > 0) {
        for (double k : {1.0, 3.0}) {
          std::vector<Eigen::Vector3d> ring;
          for (const auto& q : covarianceEllipse(l.position.head<2>(), C, k))
            ring.emplace_back(q.x(), q.y(), z);
          ell.add(ring, 120, 60, 160, true);
        }
      }
    }
    landmarks_->SetPoints(pts);
    landmarks_->SetVerts(verts);
    landmarks_->GetCellData()->SetScalars(colors);
    landmarks_->Modified();
    ell.into(ellipses_);
  }
  {  // Candidates: small crosses.
    Lines cr;
    const double s = 0.01 * extent;
    for (const auto& c : m.candidates) {
      const double z = threeD_ ? c.z() : 0.0;
      cr.add({{c.x() - s, c.y(), z}, {c.x() + s, c.y(), z}}, 230, 130, 30);
      cr.add({{c.x(), c.y() - s, z}, {c.x(), c.y() + s, z}}, 230, 130, 30);
    }
    cr.into(candidates_);
  }
  // The second and third point sets (the refined and the smoothed maps).
  auto dots = [&](const std::vector<Eigen::Vector3d>& from, vtkPolyData* into) {
    vtkNew<vtkPoints> pts;
    vtkNew<vtkCellArray> verts;
    for (const auto& q : from) {
      const vtkIdType id = pts->InsertNextPoint(q.x(), q.y(), threeD_ ? q.z() : 0.0);
      verts->InsertNextCell(1, &id);
    }
    into->SetPoints(pts);
    into->SetVerts(verts);
    into->Modified();
  };
  dots(m.refined_landmarks, refined_);
  dots(m.smoothed_landmarks, smoothed_);
  {  // Trajectories.
    Lines tr;
    for (const auto& t : m.trajectories) {
      std::vector<Eigen::Vector3d> p;
      for (const auto& q : t.poses) p.emplace_back(q.x, q.y, 0.0);
      tr.add(p, t.r, t.g, t.b);
    }
    tr.into(trajectories_);
  }
  {  // The estimate: an arrow.
    Lines est;
    if (m.has_estimate) {
      const auto& e = m.estimate;
      const double L = 0.05 * extent, h = 0.018 * extent;
      const double fx = e.forwardX(), fy = e.forwardY();
      const Eigen::Vector3d o(e.x, e.y, 0.02), t(e.x + L * fx, e.y + L * fy, 0.02);
      est.add({o, t}, 200, 30, 30);
      est.add({t, {t.x() - h * fx - 0.6 * h * fy, t.y() - h * fy + 0.6 * h * fx, 0.02}}, 200, 30, 30);
      est.add({t, {t.x() - h * fx + 0.6 * h * fy, t.y() - h * fy - 0.6 * h * fx, 0.02}}, 200, 30, 30);
    }
    est.into(estimate_);
  }

  vtkCamera* cam = renderer()->GetActiveCamera();
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  const double half = 0.55 * extent;
  const double aspect = height() > 0 ? double(width()) / double(height()) : 1.0;
  cam->SetFocalPoint(cx, cy, 0);
  if (threeD_) {
    cam->ParallelProjectionOff();
    cam->SetPosition(cx, cy - 1.6 * extent, 1.2 * extent);
    cam->SetViewUp(0, 0, 1);
    cam->SetViewAngle(35);
  } else {
    cam->ParallelProjectionOn();
    cam->SetPosition(cx, cy, 10 * extent);
    cam->SetViewUp(0, 1, 0);
    cam->SetParallelScale(std::max(half, half / std::max(aspect, 1e-3)));
  }
  renderer()->ResetCameraClippingRange();
}

}  // namespace monoscope::widgets
