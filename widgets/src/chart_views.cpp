#include "monoscope_widgets/chart_views.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <QMouseEvent>

#include <vtkAxis.h>
#include <vtkChartLegend.h>
#include <vtkChartMatrix.h>
#include <vtkChartXY.h>
#include <vtkContextActor.h>
#include <vtkContextScene.h>
#include <vtkDoubleArray.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPlotBar.h>
#include <vtkRenderer.h>
#include <vtkTable.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkVector.h>

namespace monoscope::widgets {

std::vector<double> weightedHistogram(const std::vector<double>& values,
                                      const std::vector<double>& weights, double lo, double hi,
                                      int bins) {
  std::vector<double> h(static_cast<std::size_t>(std::max(bins, 1)), 0.0);
  if (values.empty() || !(hi > lo)) return h;
  double total = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!(w > 0) || !std::isfinite(values[i])) continue;
    int b = static_cast<int>(std::floor((values[i] - lo) / (hi - lo) * bins));
    b = std::clamp(b, 0, bins - 1);
    h[static_cast<std::size_t>(b)] += w;
    total += w;
  }
  if (total > 0)
    for (auto& v : h) v /= total;
  return h;
}

namespace {

vtkSmartPointer<vtkTable> table2(const char* xn, const std::vector<double>& x, const char* yn,
                                 const std::vector<double>& y) {
  auto t = vtkSmartPointer<vtkTable>::New();
  vtkNew<vtkDoubleArray> a, b;
  a->SetName(xn);
  b->SetName(yn);
  t->AddColumn(a);
  t->AddColumn(b);
  const auto n = static_cast<vtkIdType>(std::min(x.size(), y.size()));
  t->SetNumberOfRows(n);
  for (vtkIdType i = 0; i < n; ++i) {
    t->SetValue(i, 0, x[static_cast<std::size_t>(i)]);
    t->SetValue(i, 1, y[static_cast<std::size_t>(i)]);
  }
  return t;
}

void styleChart(vtkChart* c, const std::string& title, const std::string& xl,
                const std::string& yl) {
  c->SetTitle(title);
  c->GetTitleProperties()->SetFontSize(12);
  c->GetAxis(vtkAxis::BOTTOM)->SetTitle(xl);
  c->GetAxis(vtkAxis::LEFT)->SetTitle(yl);
  for (int a : {vtkAxis::BOTTOM, vtkAxis::LEFT}) {
    c->GetAxis(a)->GetTitleProperties()->SetFontSize(11);
    c->GetAxis(a)->GetLabelProperties()->SetFontSize(10);
  }
}

void fixRange(vtkChart* c, int axis, double lo, double hi) {
  if (!(hi > lo)) hi = lo + 1;
  c->GetAxis(axis)->SetBehavior(vtkAxis::FIXED);
  c->GetAxis(axis)->SetRange(lo, hi);
}

// A histogram drawn as bars over bin centres.
void addBars(vtkChartXY* c, const std::vector<double>& h, double lo, double hi,
             unsigned char r, unsigned char g, unsigned char b) {
  const int n = static_cast<int>(h.size());
  std::vector<double> x(h.size());
  for (int i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = lo + (i + 0.5) * (hi - lo) / n;
  auto t = table2("x", x, "p", h);
  vtkPlot* p = c->AddPlot(vtkChart::BAR);
  p->SetInputData(t, 0, 1);
  p->SetColor(r, g, b, 255);
  p->GetPen()->SetColor(r, g, b);
  static_cast<vtkPlotBar*>(p)->SetWidth(static_cast<float>(0.9 * (hi - lo) / n));
  fixRange(c, vtkAxis::BOTTOM, lo, hi);
  const double top = h.empty() ? 1 : *std::max_element(h.begin(), h.end());
  fixRange(c, vtkAxis::LEFT, 0, std::max(1e-6, 1.1 * top));
}

// A vertical line at x: red (the truth) unless a grey level is given (the current frame).
void addMarker(vtkChartXY* c, double x, double top, int grey = -1) {
  auto t = table2("x", {x, x}, "y", {0, top});
  vtkPlot* p = c->AddPlot(vtkChart::LINE);
  p->SetInputData(t, 0, 1);
  if (grey >= 0) {
    const auto g = static_cast<unsigned char>(grey);
    p->SetColor(g, g, g, 255);
  } else {
    p->SetColor(200, 40, 40, 255);
  }
  p->SetWidth(2);
}

// A centred message in the view (what is missing), hidden until shown.
void setUpMessage(vtkTextActor* m, vtkRenderer* ren) {
  m->GetTextProperty()->SetFontSize(14);
  m->GetTextProperty()->SetColor(0.25, 0.25, 0.25);
  m->GetTextProperty()->SetJustificationToCentered();
  m->GetTextProperty()->SetVerticalJustificationToCentered();
  m->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  m->SetPosition(0.5, 0.5);
  m->SetVisibility(false);
  ren->AddActor2D(m);
}

}  // namespace

// ------------------------------------------------------------- ParticleHistogramView

ParticleHistogramView::ParticleHistogramView(QWidget* parent) : VtkView(parent) {
  // Four charts in one scene, laid out by hand in rebuildScene() (vtkChartMatrix 9.1 lays
  // out into a fixed rectangle and was unreliable inside a vtkContextActor).
  for (auto& c : charts_) {
    c = vtkSmartPointer<vtkChartXY>::New();
    c->SetAutoSize(false);
    actor_->GetScene()->AddItem(c);
  }
  actor_->GetScene()->SetRenderer(renderer());
  renderer()->AddActor(actor_);
  renderer()->SetBackground(1, 1, 1);
  setUpMessage(message_, renderer());
}

ParticleHistogramView::~ParticleHistogramView() = default;

void ParticleHistogramView::setModel(ParticleHistogramModel m) {
  model_ = std::move(m);
  requestRender();
}

void ParticleHistogramView::rebuildScene() {
  const auto& m = model_;
  const bool empty = m.particles.empty() && !m.empty_message.empty();
  message_->SetInput(m.empty_message.c_str());
  message_->SetVisibility(empty);
  actor_->SetVisibility(!empty);
  const float W = static_cast<float>(width() * devicePixelRatioF());
  const float H = static_cast<float>(height() * devicePixelRatioF());
  // charts_: 0 = x (top left), 1 = y (top right), 2 = beta (bottom left), 3 = N_eff.
  for (int i = 0; i < 4; ++i)
    charts_[static_cast<std::size_t>(i)]->SetSize(
        vtkRectf((i % 2) * W / 2, (i < 2 ? H / 2 : 0.0f), W / 2, H / 2));
  std::vector<double> xs, ys, bs;
  for (const auto& p : m.particles) {
    xs.push_back(p.x);
    ys.push_back(p.y);
    bs.push_back(rad2deg(wrapPi(p.beta)));
  }
  auto range = [](const std::vector<double>& v, double pad) {
    if (v.empty()) return std::pair<double, double>(-1, 1);
    auto [a, b] = std::minmax_element(v.begin(), v.end());
    const double w = std::max(*b - *a, pad);
    const double c = 0.5 * (*a + *b);
    return std::pair<double, double>(c - 0.55 * w, c + 0.55 * w);
  };
  struct Panel {
    int index;
    const std::vector<double>* v;
    const char* title;
    const char* unit;
    double truth;
  };
  const Panel panels[3] = {{0, &xs, "x marginal", "x [m]", m.truth.x},
                           {1, &ys, "y marginal", "y [m]", m.truth.y},
                           {2, &bs, "heading marginal", "beta [deg]", rad2deg(wrapPi(m.truth.beta))}};
  for (const auto& pn : panels) {
    vtkChartXY* c = charts_[static_cast<std::size_t>(pn.index)];
    c->ClearPlots();
    styleChart(c, pn.title, pn.unit, "weight");
    auto [lo, hi] = range(*pn.v, pn.v == &bs ? 2.0 : 0.05);
    const auto h = weightedHistogram(*pn.v, m.weights, lo, hi, m.bins);
    addBars(c, h, lo, hi, 60, 110, 200);
    if (m.has_truth && pn.truth >= lo && pn.truth <= hi)
      addMarker(c, pn.truth, h.empty() ? 1 : 1.05 * *std::max_element(h.begin(), h.end()));
  }
  // N_eff/N over frames.
  vtkChartXY* c = charts_[3];
  c->ClearPlots();
  styleChart(c, "N_eff / N", "frame", "");
  std::vector<double> f(m.neff_fraction.size());
  std::iota(f.begin(), f.end(), 0.0);
  if (!f.empty()) {
    auto t = table2("frame", f, "neff", m.neff_fraction);
    vtkPlot* p = c->AddPlot(vtkChart::LINE);
    p->SetInputData(t, 0, 1);
    p->SetColor(30, 140, 60, 255);
    p->SetWidth(1.5);
    if (m.current_frame >= 0) addMarker(c, double(m.current_frame), 1.0, 110);  // grey: "now"
  }
  fixRange(c, vtkAxis::BOTTOM, 0, std::max<double>(1, double(f.size())));
  fixRange(c, vtkAxis::LEFT, 0, 1.05);
}

// ------------------------------------------------------------- DepthHistogramView

DepthHistogramView::DepthHistogramView(QWidget* parent) : VtkView(parent) {
  actor_->GetScene()->AddItem(chart_);
  actor_->GetScene()->SetRenderer(renderer());
  renderer()->AddActor(actor_);
  renderer()->SetBackground(1, 1, 1);
  setUpMessage(message_, renderer());
}

DepthHistogramView::~DepthHistogramView() = default;

void DepthHistogramView::setModel(DepthHistogramModel m) {
  model_ = std::move(m);
  requestRender();
}

void DepthHistogramView::rebuildScene() {
  const auto& m = model_;
  const bool empty = m.depths_m.empty() && !m.empty_message.empty();
  message_->SetInput(m.empty_message.c_str());
  message_->SetVisibility(empty);
  actor_->SetVisibility(!empty);
  chart_->ClearPlots();
  std::string title = m.title.empty() ? "no candidate selected" : m.title;
  if (m.converted) title += "  (converted: depth " + std::to_string(m.mean_m).substr(0, 5) + " m)";
  styleChart(chart_, title, "depth along the ray [m]", "probability");
  if (m.depths_m.empty()) {
    fixRange(chart_, vtkAxis::BOTTOM, 0, 5);
    fixRange(chart_, vtkAxis::LEFT, 0, 1);
    return;
  }
  std::vector<double> live, dead;
  for (std::size_t i = 0; i < m.depths_m.size(); ++i) {
    const bool pr = i < m.pruned.size() && m.pruned[i];
    live.push_back(pr ? 0.0 : m.weights[i]);
    dead.push_back(pr ? 0.002 : 0.0);
  }
  auto [lo, hi] = std::minmax_element(m.depths_m.begin(), m.depths_m.end());
  const double spacing = m.depths_m.size() > 1 ? (*hi - *lo) / double(m.depths_m.size() - 1) : 0.1;
  for (int pass = 0; pass < 2; ++pass) {
    auto t = table2("depth", m.depths_m, "p", pass == 0 ? live : dead);
    vtkPlot* p = chart_->AddPlot(vtkChart::BAR);
    p->SetInputData(t, 0, 1);
    if (pass == 0) {
      p->SetColor(220, 120, 30, 255);
      p->GetPen()->SetColor(220, 120, 30);
    } else {
      p->SetColor(170, 170, 170, 255);
      p->GetPen()->SetColor(170, 170, 170);
    }
    static_cast<vtkPlotBar*>(p)->SetWidth(static_cast<float>(0.8 * std::max(spacing, 1e-3)));
  }
  fixRange(chart_, vtkAxis::BOTTOM, *lo - spacing, *hi + spacing);
  const double top = *std::max_element(live.begin(), live.end());
  fixRange(chart_, vtkAxis::LEFT, 0, std::max(1e-6, 1.1 * top));
}

// ------------------------------------------------------------- SeriesView

SeriesView::SeriesView(QWidget* parent) : VtkView(parent) {
  actor_->GetScene()->AddItem(chart_);
  actor_->GetScene()->SetRenderer(renderer());
  renderer()->AddActor(actor_);
  renderer()->SetBackground(1, 1, 1);
  chart_->SetShowLegend(true);
  message_->GetTextProperty()->SetFontSize(14);
  message_->GetTextProperty()->SetColor(0.25, 0.25, 0.25);
  message_->GetTextProperty()->SetJustificationToCentered();
  message_->GetTextProperty()->SetVerticalJustificationToCentered();
  message_->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  message_->SetPosition(0.5, 0.5);
  message_->SetVisibility(false);
  renderer()->AddActor2D(message_);
}

SeriesView::~SeriesView() = default;

double SeriesView::timeAt(const QPoint& pos) const {
  vtkAxis* a = chart_->GetAxis(vtkAxis::BOTTOM);
  const float x = static_cast<float>(pos.x() * devicePixelRatioF());
  const float x0 = a->GetPoint1()[0], x1 = a->GetPoint2()[0];
  if (model_.series.empty() || !(x1 > x0) || x < x0 || x > x1) return std::nan("");
  return a->GetMinimum() + (x - x0) / (x1 - x0) * (a->GetMaximum() - a->GetMinimum());
}

void SeriesView::mousePressEvent(QMouseEvent* e) {
  const double t = timeAt(e->pos());
  if (e->button() == Qt::LeftButton && std::isfinite(t)) emit timeClicked(t);
  VtkView::mousePressEvent(e);
}

void SeriesView::setModel(SeriesModel m) {
  model_ = std::move(m);
  requestRender();
}

void SeriesView::rebuildScene() {
  const bool empty = std::none_of(model_.series.begin(), model_.series.end(),
                                  [](const Series& s) { return !s.t.empty(); });
  message_->SetInput(model_.title.c_str());
  message_->SetVisibility(empty);
  actor_->SetVisibility(!empty);
  int panels = 1;
  for (const auto& s : model_.series) panels = std::max(panels, s.panel + 1);
  // Panel 0 fills the view on its own (auto size); more panels are laid out by hand, as in
  // ParticleHistogramView.
  while (static_cast<int>(more_.size()) < panels - 1) {
    more_.push_back(vtkSmartPointer<vtkChartXY>::New());
    more_.back()->SetShowLegend(true);
    more_.back()->SetAutoSize(false);
    actor_->GetScene()->AddItem(more_.back());
  }
  chart_->SetAutoSize(panels == 1);
  const float W = static_cast<float>(width() * devicePixelRatioF());
  const float H = static_cast<float>(height() * devicePixelRatioF());
  for (int k = 0; k < static_cast<int>(more_.size()) + 1; ++k) {
    vtkChartXY* c = k == 0 ? chart_.GetPointer() : more_[static_cast<std::size_t>(k - 1)].Get();
    c->ClearPlots();
    c->SetVisible(k < panels);
    if (k >= panels) continue;
    if (panels > 1) c->SetSize(vtkRectf(0, H * (panels - 1 - k) / panels, W, H / panels));
    const std::string& yl = k == 0 ? model_.y_label
                            : static_cast<std::size_t>(k - 1) < model_.panel_y_labels.size()
                                ? model_.panel_y_labels[static_cast<std::size_t>(k - 1)]
                                : std::string();
    styleChart(c, k == 0 ? model_.title : std::string(), model_.x_label, yl);
    double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    bool first = true;
    for (const auto& s : model_.series) {
      if (s.t.empty() || s.panel != k) continue;
      auto t = table2("t", s.t, s.name.c_str(), s.v);
      vtkPlot* p = c->AddPlot(vtkChart::LINE);
      p->SetInputData(t, 0, 1);
      p->SetColor(s.r, s.g, s.b, 255);
      p->SetWidth(1.5);
      auto [a, b] = std::minmax_element(s.t.begin(), s.t.end());
      auto [lo, hi] = std::minmax_element(s.v.begin(), s.v.end());
      if (first) {
        x0 = *a; x1 = *b; y0 = *lo; y1 = *hi;
        first = false;
      } else {
        x0 = std::min(x0, *a); x1 = std::max(x1, *b);
        y0 = std::min(y0, *lo); y1 = std::max(y1, *hi);
      }
    }
    const double pad = std::max(1e-9, 0.08 * (y1 - y0));
    if (model_.has_cursor) {
      auto t = table2("t", {model_.cursor_t, model_.cursor_t}, "cursor", {y0 - pad, y1 + pad});
      vtkPlot* p = c->AddPlot(vtkChart::LINE);
      p->SetInputData(t, 0, 1);
      p->SetColor(200, 40, 40, 255);
      p->SetLabel("now");
    }
    fixRange(c, vtkAxis::BOTTOM, x0, x1 > x0 ? x1 : x0 + 1);
    fixRange(c, vtkAxis::LEFT, y0 - pad, y1 + pad);
  }
}

}  // namespace monoscope::widgets
