#include "monoscope_widgets/map_view.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <QMouseEvent>
#include <QToolTip>
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCallbackCommand.h>
#include <vtkCellData.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkLegendScaleActor.h>
#include <vtkObjectFactory.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkTextProperty.h>
#include <vtkAxisActor2D.h>
#include <vtkProperty2D.h>
#include <vtkRenderWindow.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>

namespace monoscope::widgets {

// 2-D: a left drag pans (never tilts); 3-D: the trackball's rotation. The wheel and a right
// drag zoom, a middle drag pans, in both.
class MapInteractorStyle : public vtkInteractorStyleTrackballCamera {
 public:
  static MapInteractorStyle* New();
  vtkTypeMacro(MapInteractorStyle, vtkInteractorStyleTrackballCamera)
  bool twoD = true;
  void OnLeftButtonDown() override {
    if (!twoD) {
      vtkInteractorStyleTrackballCamera::OnLeftButtonDown();
      return;
    }
    FindPokedRenderer(Interactor->GetEventPosition()[0], Interactor->GetEventPosition()[1]);
    if (!CurrentRenderer) return;
    GrabFocus(EventCallbackCommand);
    StartPan();
  }
  void OnLeftButtonUp() override {
    if (!twoD) {
      vtkInteractorStyleTrackballCamera::OnLeftButtonUp();
      return;
    }
    if (State == VTKIS_PAN) {
      EndPan();
      if (Interactor) ReleaseFocus();
    }
  }
};
vtkStandardNewMacro(MapInteractorStyle)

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
constexpr std::size_t kFullEllipses = 50;  // beyond this many landmarks, 1-sigma only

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

const std::vector<std::string>& MapView::layerNames() {
  static const std::vector<std::string> names = {
      "ground truth", "odometry", "estimate", "smoothed", "refined", "particles",
      "landmarks", "candidates", "ellipses", "true map", "grid"};
  return names;
}

void MapView::layerColour(const std::string& layer, unsigned char rgb[3]) {
  static const std::pair<const char*, std::array<unsigned char, 3>> colours[] = {
      {"ground truth", {30, 160, 60}}, {"odometry", {150, 150, 150}}, {"estimate", {40, 80, 220}},
      {"smoothed", {140, 65, 180}},    {"refined", {0, 150, 150}},    {"particles", {90, 90, 255}},
      {"landmarks", {40, 40, 40}},     {"candidates", {230, 130, 30}}, {"ellipses", {170, 120, 200}},
      {"true map", {120, 120, 120}},   {"grid", {215, 215, 215}}};
  for (const auto& [n, c] : colours)
    if (layer == n) {
      std::copy(c.begin(), c.end(), rgb);
      return;
    }
  rgb[0] = rgb[1] = rgb[2] = 0;
}

void MapView::setLayerVisible(const std::string& layer, bool on) {
  hidden_.erase(std::remove(hidden_.begin(), hidden_.end(), layer), hidden_.end());
  if (!on) hidden_.push_back(layer);
  requestRender();
}

bool MapView::layerVisible(const std::string& layer) const {
  return std::find(hidden_.begin(), hidden_.end(), layer) == hidden_.end();
}

double MapView::cameraScale() const { return renderer()->GetActiveCamera()->GetParallelScale(); }

std::array<double, 3> MapView::cameraFocus() const {
  std::array<double, 3> f{};
  renderer()->GetActiveCamera()->GetFocalPoint(f.data());
  return f;
}

std::array<double, 3> MapView::cameraDirection() const {
  std::array<double, 3> d{};
  renderer()->GetActiveCamera()->GetDirectionOfProjection(d.data());
  return d;
}

void MapView::fit() {
  autoFit_ = true;
  requestRender();
}

void MapView::setFollow(bool on) {
  follow_ = on;
  requestRender();
}

MapView::MapView(QWidget* parent) : VtkView(parent) {
  setMouseTracking(true);  // hover texts without a button pressed
  attach(grid_, gridActor_, renderer())->GetProperty()->SetLineWidth(1);
  attach(truth_, truthActor_, renderer())->GetProperty()->SetLineWidth(1.5);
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
  // The scale: distance rulers along the bottom and the left, and a scale bar.
  scale_ = vtkSmartPointer<vtkLegendScaleActor>::New();
  scale_->SetLabelModeToDistance();
  scale_->TopAxisVisibilityOff();
  scale_->RightAxisVisibilityOff();
  scale_->SetBottomBorderOffset(40);
  scale_->SetLeftBorderOffset(50);
  for (vtkAxisActor2D* a : {scale_->GetBottomAxis(), scale_->GetLeftAxis()}) {
    a->GetProperty()->SetColor(0.35, 0.35, 0.35);
    a->GetLabelTextProperty()->SetColor(0.25, 0.25, 0.25);
  }
  scale_->GetLegendLabelProperty()->SetColor(0.25, 0.25, 0.25);
  scale_->GetLegendTitleProperty()->SetColor(0.25, 0.25, 0.25);
  renderer()->AddViewProp(scale_);
  // Moving the camera (wheel, drag) ends the automatic framing until fit().
  style_ = vtkSmartPointer<MapInteractorStyle>::New();
  if (auto* iren = renderWindow()->GetInteractor()) iren->SetInteractorStyle(style_);
  vtkNew<vtkCallbackCommand> moved;
  moved->SetClientData(this);
  moved->SetCallback([](vtkObject*, unsigned long, void* self, void*) {
    static_cast<MapView*>(self)->autoFit_ = false;
  });
  style_->AddObserver(vtkCommand::StartInteractionEvent, moved);
}

MapView::~MapView() = default;

void MapView::setModel(MapModel m) {
  model_ = std::move(m);
  requestRender();
}

void MapView::set3d(bool on) {
  threeD_ = on;
  style_->twoD = !on;
  autoFit_ = true;  // a new viewpoint: frame the log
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
  auto shown = [&](const char* layer) { return layerVisible(layer); };
  particleActor_->SetVisibility(shown("particles"));
  landmarkActor_->SetVisibility(shown("landmarks"));
  ellipseActor_->SetVisibility(shown("ellipses"));
  estimateActor_->SetVisibility(shown("estimate"));
  candidateActor_->SetVisibility(shown("candidates"));
  refinedActor_->SetVisibility(shown("refined"));
  smoothedActor_->SetVisibility(shown("smoothed"));
  truthActor_->SetVisibility(shown("true map"));
  gridActor_->SetVisibility(shown("grid") && !threeD_);
  scale_->SetVisibility(shown("grid") && !threeD_);
  {  // The grid: lines every 1, 2 or 5 x 10^k m, about ten across the log.
    Lines g;
    const double raw = extent / 10.0;
    const double p10 = std::pow(10.0, std::floor(std::log10(raw)));
    const double step = raw / p10 < 2 ? p10 : raw / p10 < 5 ? 2 * p10 : 5 * p10;
    const double pad = 0.5 * extent;
    for (double x = std::floor((x0 - pad) / step) * step; x <= x1 + pad; x += step)
      g.add({{x, y0 - pad, -0.01}, {x, y1 + pad, -0.01}}, 225, 225, 225);
    for (double y = std::floor((y0 - pad) / step) * step; y <= y1 + pad; y += step)
      g.add({{x0 - pad, y, -0.01}, {x1 + pad, y, -0.01}}, 225, 225, 225);
    g.into(grid_);
  }
  {  // The true map (SLAM): grey diamonds.
    Lines t;
    const double s = 0.012 * extent;
    for (const auto& l : m.true_landmarks) {
      const auto& q = l.position;
      const double z = threeD_ ? q.z() : 0.0;
      t.add({{q.x() - s, q.y(), z}, {q.x(), q.y() + s, z}, {q.x() + s, q.y(), z}, {q.x(), q.y() - s, z}},
            120, 120, 120, true);
    }
    // Each estimated landmark's error: a line to its true landmark.
    for (const auto& l : m.landmarks) {
      if (!l.has_truth) continue;
      const double ze = threeD_ ? l.position.z() : 0.0, zt = threeD_ ? l.truth.z() : 0.0;
      t.add({{l.position.x(), l.position.y(), ze}, {l.truth.x(), l.truth.y(), zt}}, 205, 90, 90);
    }
    t.into(truth_);
  }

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
        // Many landmarks: the 1-sigma ellipse only, so that the paths stay visible.
        const bool few = m.landmarks.size() <= kFullEllipses;
        for (double k : {1.0, 3.0}) {
          if (k > 1.0 && !few) continue;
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
      if (!layerVisible(t.name)) continue;
      // Above the ellipses in the top view.
      std::vector<Eigen::Vector3d> p;
      for (const auto& q : t.poses) p.emplace_back(q.x, q.y, threeD_ ? 0.0 : 0.01);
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

  if (autoFit_) placeCamera(x0, x1, y0, y1);
  vtkCamera* cam = renderer()->GetActiveCamera();
  if (follow_ && m.has_estimate) {
    // Keep the estimate at the centre, at the user's zoom and viewpoint.
    double f[3], p[3];
    cam->GetFocalPoint(f);
    cam->GetPosition(p);
    const double dx = m.estimate.x - f[0], dy = m.estimate.y - f[1];
    cam->SetFocalPoint(f[0] + dx, f[1] + dy, f[2]);
    cam->SetPosition(p[0] + dx, p[1] + dy, p[2]);
  }
  renderer()->ResetCameraClippingRange();
}

namespace {
QString metres(const Eigen::Vector3d& p, bool z) {
  QString s = QString("x %1 m, y %2 m").arg(p.x(), 0, 'f', 2).arg(p.y(), 0, 'f', 2);
  if (z) s += QString(", z %1 m").arg(p.z(), 0, 'f', 2);
  return s;
}
}  // namespace

QString MapView::hoverText(const QPoint& pos) const {
  const double dpr = devicePixelRatioF();
  const double px = pos.x() * dpr, py = (height() - pos.y()) * dpr;  // VTK's display: y up
  vtkRenderer* ren = renderer();
  double best = 8.0 * dpr;
  const MapLandmark* hit = nullptr;
  bool hitTrue = false;
  auto consider = [&](const MapLandmark& l, bool truth) {
    ren->SetWorldPoint(l.position.x(), l.position.y(), threeD_ ? l.position.z() : 0.0, 1.0);
    ren->WorldToDisplay();
    const double* d = ren->GetDisplayPoint();
    const double dist = std::hypot(d[0] - px, d[1] - py);
    if (dist < best) {
      best = dist;
      hit = &l;
      hitTrue = truth;
    }
  };
  if (layerVisible("landmarks"))
    for (const auto& l : model_.landmarks) consider(l, false);
  if (layerVisible("true map"))
    for (const auto& l : model_.true_landmarks) consider(l, true);
  if (!hit) return {};
  const bool z = threeD_;
  if (hitTrue) {
    QString s = QString("true landmark %1: %2").arg(hit->id).arg(metres(hit->position, z));
    for (const auto& e : model_.landmarks)
      if (e.has_truth && e.truth_id == hit->id)
        s += QString("\nestimated as landmark %1, error %2 m").arg(e.id)
                 .arg((e.position - e.truth).head<2>().norm(), 0, 'f', 3);
    return s;
  }
  QString s = QString("landmark %1: %2").arg(hit->id).arg(metres(hit->position, z));
  const Eigen::Vector3d sd = hit->covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  if (sd.head<2>().norm() > 0)
    s += QString("\nsd x %1 m, y %2 m").arg(sd.x(), 0, 'f', 3).arg(sd.y(), 0, 'f', 3);
  if (hit->matched) s += "\nobserved at this frame";
  if (hit->has_truth) {
    const Eigen::Vector3d e = hit->position - hit->truth;
    s += QString("\nerror %1 m in x-y (%2 m in 3-D) to true landmark %3 (%4)")
             .arg(e.head<2>().norm(), 0, 'f', 3).arg(e.norm(), 0, 'f', 3).arg(hit->truth_id)
             .arg(hit->truth_by_id ? "same id" : "the nearest");
  }
  return s;
}

void MapView::mouseMoveEvent(QMouseEvent* e) {
  VtkView::mouseMoveEvent(e);
  if (e->buttons() != Qt::NoButton) return;  // panning or zooming
  const QString t = hoverText(e->pos());
  if (t.isEmpty()) QToolTip::hideText();
  else QToolTip::showText(e->globalPos(), t, this);
}

void MapView::placeCamera(double x0, double x1, double y0, double y1) {
  const double extent = std::max({x1 - x0, y1 - y0, 0.5});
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
}

}  // namespace monoscope::widgets
