#include "monoscope_widgets/image_view.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QToolTip>
#include <QWheelEvent>

#include "monoscope_widgets/map_view.h"  // covarianceEllipse

namespace monoscope::widgets {

namespace {
QColor outcomeColor(FeatureOutcome o) {
  switch (o) {
    case FeatureOutcome::Matched: return QColor(40, 200, 70);
    case FeatureOutcome::NewCandidate: return QColor(250, 150, 20);
    case FeatureOutcome::Unmatched: return QColor(170, 170, 170);
    case FeatureOutcome::GatedOut: return QColor(230, 40, 40);
  }
  return Qt::white;
}
const char* outcomeName(FeatureOutcome o) {
  switch (o) {
    case FeatureOutcome::Matched: return "matched";
    case FeatureOutcome::NewCandidate: return "new candidate";
    case FeatureOutcome::Unmatched: return "unmatched";
    case FeatureOutcome::GatedOut: return "gated out";
  }
  return "?";
}
}  // namespace

ImageView::ImageView(QWidget* parent) : QWidget(parent) {
  setMouseTracking(true);
  setMinimumSize(200, 150);
  setAttribute(Qt::WA_OpaquePaintEvent);
}

void ImageView::setModel(ImageViewModel m) {
  model_ = std::move(m);
  if (selected_ >= static_cast<int>(model_.features.size())) selected_ = -1;
  update();
}

void ImageView::setShowComparison(bool on) {
  showComparison_ = on;
  update();
}

void ImageView::selectFeature(int f) {
  selected_ = f;
  selectedPrediction_ = -1;
  update();
}

void ImageView::selectPair(int prediction, int feature) {
  selected_ = feature;
  selectedPrediction_ = prediction;
  // Zoomed in and the feature out of sight: centre it (the pair came from the matrix).
  if (feature >= 0 && static_cast<std::size_t>(feature) < model_.features.size()) {
    const auto& f = model_.features[static_cast<std::size_t>(feature)];
    const QPointF at = toWidget(QPointF(f.x, f.y));
    if (!QRectF(rect()).contains(at)) pan_ += QPointF(width() / 2.0, height() / 2.0) - at;
  }
  update();
}

QTransform ImageView::imageToWidget() const {
  const QSize is = model_.image.isNull() ? QSize(640, 480) : model_.image.size();
  const double s = zoom_ * std::min(width() / double(is.width()), height() / double(is.height()));
  const double ox = 0.5 * (width() - s * is.width()) + pan_.x();
  const double oy = 0.5 * (height() - s * is.height()) + pan_.y();
  return QTransform(s, 0, 0, s, ox, oy);
}

void ImageView::setOutcomeVisible(FeatureOutcome o, bool on) {
  hidden_[static_cast<int>(o)] = !on;
  update();
}

int ImageView::outcomeCount(FeatureOutcome o) const {
  return static_cast<int>(std::count(model_.outcome.begin(), model_.outcome.end(), o));
}

bool ImageView::featureShown(std::size_t f) const {
  const FeatureOutcome o = f < model_.outcome.size() ? model_.outcome[f] : FeatureOutcome::Unmatched;
  return outcomeVisible(o);
}

void ImageView::zoomAt(const QPointF& wp, double factor) {
  const QPointF ip = imageToWidget().inverted().map(wp);  // the pixel under the cursor stays put
  zoom_ = std::clamp(zoom_ * factor, 1.0, 64.0);
  const QPointF now = imageToWidget().map(ip);
  pan_ += wp - now;
  if (zoom_ == 1.0) pan_ = QPointF();
  update();
}

void ImageView::resetView() {
  zoom_ = 1.0;
  pan_ = QPointF();
  update();
}

void ImageView::wheelEvent(QWheelEvent* e) {
  zoomAt(e->position(), std::pow(1.25, e->angleDelta().y() / 120.0));
  e->accept();
}

void ImageView::mouseDoubleClickEvent(QMouseEvent*) { resetView(); }

void ImageView::mouseReleaseEvent(QMouseEvent*) { panning_ = false; }

int ImageView::featureAt(const QPointF& wp) const {
  const QPointF p = imageToWidget().inverted().map(wp);
  const double scale = imageToWidget().m11();
  int best = -1;
  double bestD = 8.0 / std::max(scale, 1e-6);
  for (std::size_t i = 0; i < model_.features.size(); ++i) {
    if (!featureShown(i)) continue;
    const double d = std::hypot(model_.features[i].x - p.x(), model_.features[i].y - p.y());
    if (d < bestD) {
      bestD = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

QString ImageView::explainFeature(int f) const {
  if (f < 0 || f >= static_cast<int>(model_.features.size())) return {};
  const auto fi = static_cast<std::size_t>(f);
  const auto& ft = model_.features[fi];
  const FeatureOutcome o = fi < model_.outcome.size() ? model_.outcome[fi] : FeatureOutcome::Unmatched;
  QString s = QString("feature %1 at (%2, %3) px, size %4, sign %5: %6")
                  .arg(f).arg(ft.x, 0, 'f', 1).arg(ft.y, 0, 'f', 1).arg(ft.size, 0, 'f', 1)
                  .arg(ft.sign).arg(outcomeName(o));
  const int mp = fi < model_.matched_prediction.size() ? model_.matched_prediction[fi] : -1;
  if (mp >= 0 && mp < static_cast<int>(model_.predictions.size()))
    s += QString(" to landmark %1").arg(model_.predictions[static_cast<std::size_t>(mp)].landmark_id);
  if (!model_.cost.empty()) {
    s += "\ncost row:";
    std::vector<std::pair<double, int>> row;
    for (std::size_t r = 0; r < model_.cost.size(); ++r)
      if (fi < model_.cost[r].size()) row.emplace_back(model_.cost[r][fi], static_cast<int>(r));
    std::sort(row.begin(), row.end());
    int shown = 0;
    for (const auto& [c, r] : row) {
      if (shown++ >= 6) break;
      const int id = model_.predictions[static_cast<std::size_t>(r)].landmark_id;
      s += std::isfinite(c) ? QString("\n  landmark %1: %2%3").arg(id).arg(c, 0, 'g', 4).arg(r == mp ? "  <- chosen" : "")
                            : QString("\n  landmark %1: forbidden (gate or sign)").arg(id);
    }
    if (o == FeatureOutcome::NewCandidate)
      s += "\nno landmark was cheaper than leaving it unmatched: it starts a candidate";
    if (o == FeatureOutcome::GatedOut) s += "\nevery landmark near it was forbidden by the gate";
  }
  return s;
}

void ImageView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(30, 30, 30));
  p.setRenderHint(QPainter::Antialiasing, true);
  const QTransform T = imageToWidget();
  const double s = T.m11();
  if (!model_.image.isNull()) {
    p.setTransform(T);
    p.drawImage(QPointF(0, 0), model_.image);
    p.resetTransform();
  } else {
    p.setPen(QColor(180, 180, 180));
    p.drawText(rect(), Qt::AlignCenter, "no image");
  }
  auto W = [&](double x, double y) { return T.map(QPointF(x, y)); };

  // Predictions with ellipses: only those inside the image.
  const QRectF inside = model_.image.isNull() ? QRectF() : QRectF(QPointF(0, 0), QSizeF(model_.image.size()));
  auto inView = [&](const ImagePrediction& pr) { return inside.isNull() || inside.contains(pr.x, pr.y); };
  for (std::size_t i = 0; i < model_.predictions.size(); ++i) {
    const auto& pr = model_.predictions[i];
    if (!inView(pr)) continue;
    const bool sel = static_cast<int>(i) == selectedPrediction_;
    for (double k : {1.0, 3.0}) {
      QPainterPath path;
      const auto pts = covarianceEllipse({pr.x, pr.y}, pr.cov, k, 40);
      path.moveTo(W(pts[0].x(), pts[0].y()));
      for (std::size_t j = 1; j < pts.size(); ++j) path.lineTo(W(pts[j].x(), pts[j].y()));
      path.closeSubpath();
      const QColor base = pr.matched ? QColor(90, 170, 255) : QColor(150, 150, 150);
      p.setPen(QPen(sel ? QColor(255, 255, 0) : QColor(base.red(), base.green(), base.blue(), k == 1.0 ? 230 : 120),
                    sel ? 2.0 : 1.0));
      p.setBrush(Qt::NoBrush);
      p.drawPath(path);
    }
    p.drawLine(W(pr.x - 3 / s, pr.y), W(pr.x + 3 / s, pr.y));
    p.drawLine(W(pr.x, pr.y - 3 / s), W(pr.x, pr.y + 3 / s));
  }
  // Assignment lines.
  for (std::size_t f = 0; f < model_.features.size(); ++f) {
    if (!featureShown(f)) continue;
    const auto& ft = model_.features[f];
    const FeatureOutcome o = f < model_.outcome.size() ? model_.outcome[f] : FeatureOutcome::Unmatched;
    const int mp = f < model_.matched_prediction.size() ? model_.matched_prediction[f] : -1;
    if (o == FeatureOutcome::Matched && mp >= 0 && mp < static_cast<int>(model_.predictions.size())) {
      const auto& pr = model_.predictions[static_cast<std::size_t>(mp)];
      p.setPen(QPen(outcomeColor(o), 2.0));
      p.drawLine(W(ft.x, ft.y), W(pr.x, pr.y));
    }
    const int gp = f < model_.best_gated_prediction.size() ? model_.best_gated_prediction[f] : -1;
    if (o == FeatureOutcome::GatedOut && gp >= 0 && gp < static_cast<int>(model_.predictions.size())) {
      const auto& pr = model_.predictions[static_cast<std::size_t>(gp)];
      p.setPen(QPen(outcomeColor(o), 1.0, Qt::DashLine));
      p.drawLine(W(ft.x, ft.y), W(pr.x, pr.y));
    }
  }
  if (showComparison_) {
    p.setPen(QPen(QColor(230, 60, 230), 1.2, Qt::DotLine));
    for (const auto& [f, pr] : model_.comparison) {
      if (f < 0 || pr < 0 || f >= static_cast<int>(model_.features.size()) ||
          pr >= static_cast<int>(model_.predictions.size()))
        continue;
      if (!featureShown(static_cast<std::size_t>(f))) continue;
      const auto& ft = model_.features[static_cast<std::size_t>(f)];
      const auto& pp = model_.predictions[static_cast<std::size_t>(pr)];
      p.drawLine(W(ft.x, ft.y), W(pp.x, pp.y));
    }
  }
  // Keypoints.
  for (std::size_t f = 0; f < model_.features.size(); ++f) {
    if (!featureShown(f)) continue;
    const auto& ft = model_.features[f];
    const FeatureOutcome o = f < model_.outcome.size() ? model_.outcome[f] : FeatureOutcome::Unmatched;
    const QPointF c = W(ft.x, ft.y);
    const double r = std::max(2.0, 0.5 * ft.size * s);
    const bool sel = static_cast<int>(f) == selected_;
    QColor col = outcomeColor(o);
    p.setPen(QPen(sel ? QColor(255, 255, 0) : col, sel ? 2.5 : (ft.sign < 0 ? 1.0 : 1.5),
                  ft.sign < 0 ? Qt::DashLine : Qt::SolidLine));
    p.setBrush(Qt::NoBrush);
    p.drawEllipse(c, r, r);
    if (ft.angle_deg >= 0) {
      const double a = ft.angle_deg * 3.14159265358979 / 180.0;  // OpenCV: degrees, image axes
      p.drawLine(c, c + QPointF(r * std::cos(a), r * std::sin(a)));
    }
  }
  // Caption and legend.
  p.setPen(Qt::white);
  int inViewCount = 0;
  for (const auto& pr : model_.predictions) inViewCount += inView(pr);
  QString legend = QString::fromStdString(model_.caption) +
                   QString("   %1 features, %2 predictions in view").arg(model_.features.size()).arg(inViewCount);
  if (!model_.outcome.empty())
    legend += QString("   matched %1, new %2, unmatched %3, gated out %4")
                  .arg(outcomeCount(FeatureOutcome::Matched)).arg(outcomeCount(FeatureOutcome::NewCandidate))
                  .arg(outcomeCount(FeatureOutcome::Unmatched)).arg(outcomeCount(FeatureOutcome::GatedOut));
  if (showComparison_ && !model_.comparison_name.empty())
    legend += "   comparing: " + QString::fromStdString(model_.comparison_name);
  p.fillRect(QRect(0, 0, width(), 18), QColor(0, 0, 0, 150));
  p.drawText(QRect(6, 0, width() - 12, 18), Qt::AlignVCenter | Qt::AlignLeft, legend);
}

void ImageView::mouseMoveEvent(QMouseEvent* e) {
  if (panning_) {
    pan_ += e->pos() - panFrom_;
    panFrom_ = e->pos();
    update();
    return;
  }
  const int f = featureAt(e->pos());
  if (f >= 0) {
    emit featureHovered(f);
    QToolTip::showText(e->globalPos(), explainFeature(f), this);
  } else {
    QToolTip::hideText();
  }
}

void ImageView::mousePressEvent(QMouseEvent* e) {
  const int f = featureAt(e->pos());
  if ((f < 0 && e->button() == Qt::LeftButton) || e->button() == Qt::MiddleButton) {
    panning_ = zoom_ > 1.0 || e->button() == Qt::MiddleButton;  // a drag from an empty spot pans
    panFrom_ = e->pos();
  }
  selectFeature(f);
  emit featureSelected(f);
}

// ------------------------------------------------------------- BearingStrip

BearingStrip::BearingStrip(QWidget* parent) : QWidget(parent) { setMinimumHeight(70); }

void BearingStrip::setModel(BearingStripModel m) {
  model_ = std::move(m);
  update();
}

void BearingStrip::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing, true);
  p.fillRect(rect(), QColor(250, 250, 248));
  const double fov = std::max(1e-3, model_.fov_half_rad);
  const double margin = 30;
  // + bearing = left of the robot = left on the strip.
  auto X = [&](double b) { return margin + (fov - b) / (2 * fov) * (width() - 2 * margin); };
  const double yTop = 22, yBot = height() - 22;
  p.setPen(QColor(190, 190, 190));
  p.drawLine(QPointF(X(fov), 0.5 * (yTop + yBot)), QPointF(X(-fov), 0.5 * (yTop + yBot)));
  for (double b : {-fov, -fov / 2, 0.0, fov / 2, fov}) {
    p.drawLine(QPointF(X(b), yTop - 4), QPointF(X(b), yBot + 4));
    p.drawText(QRectF(X(b) - 30, yBot + 4, 60, 16), Qt::AlignCenter,
               QString::number(b * 180 / 3.14159265358979, 'f', 0) + QString::fromUtf8("°"));
  }
  p.setPen(QPen(QColor(40, 180, 70), 1.5));
  for (const auto& [m, pr] : model_.pairs) {
    if (m < 0 || pr < 0 || m >= static_cast<int>(model_.measured.size()) ||
        pr >= static_cast<int>(model_.predicted.size()))
      continue;
    p.drawLine(QPointF(X(model_.measured[static_cast<std::size_t>(m)]), yTop + 8),
               QPointF(X(model_.predicted[static_cast<std::size_t>(pr)]), yBot - 8));
  }
  p.setPen(QPen(QColor(30, 90, 210), 2.5));
  for (std::size_t i = 0; i < model_.measured.size(); ++i) {
    const double x = X(model_.measured[i]);
    p.drawLine(QPointF(x, yTop - 6), QPointF(x, yTop + 8));
    if (i < model_.measured_id.size() && model_.measured_id[i] >= 0)
      p.drawText(QRectF(x - 20, 0, 40, 14), Qt::AlignCenter, QString::number(model_.measured_id[i]));
  }
  p.setPen(QPen(QColor(230, 130, 20), 2.5));
  for (std::size_t i = 0; i < model_.predicted.size(); ++i) {
    const double x = X(model_.predicted[i]);
    p.drawLine(QPointF(x, yBot - 8), QPointF(x, yBot + 6));
  }
  p.setPen(QColor(60, 60, 60));
  p.drawText(QRectF(4, 0.5 * (yTop + yBot) - 8, margin, 16), Qt::AlignLeft, "meas");
}

}  // namespace monoscope::widgets
