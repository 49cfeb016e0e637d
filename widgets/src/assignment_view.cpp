#include "monoscope_widgets/assignment_view.h"

#include <algorithm>
#include <cmath>

#include <QMouseEvent>
#include <QPainter>
#include <QToolTip>
#include <QWheelEvent>

namespace monoscope::widgets {

AssignmentView::AssignmentView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(160, 120);
  setMouseTracking(true);  // hover texts
}

void AssignmentView::setModel(AssignmentViewModel m) {
  model_ = std::move(m);
  choose();
  update();
}

void AssignmentView::setGatedOnly(bool on) {
  gatedOnly_ = on;
  choose();
  update();
}

void AssignmentView::choose() {
  const int rows = static_cast<int>(model_.cost.size());
  const int cols = rows ? static_cast<int>(model_.cost[0].size()) : 0;
  std::vector<char> keepR(static_cast<std::size_t>(rows), !gatedOnly_), keepC(static_cast<std::size_t>(cols), !gatedOnly_);
  for (int r = 0; r < rows; ++r) {
    const auto ur = static_cast<std::size_t>(r);
    for (int c = 0; c < cols; ++c)
      if (std::isfinite(model_.cost[ur][static_cast<std::size_t>(c)])) keepR[ur] = keepC[static_cast<std::size_t>(c)] = 1;
    const int chosen = ur < model_.row_to_col.size() ? model_.row_to_col[ur] : -1;
    if (chosen >= 0 && chosen < cols) keepR[ur] = keepC[static_cast<std::size_t>(chosen)] = 1;
  }
  if (selRow_ >= 0 && selRow_ < rows) keepR[static_cast<std::size_t>(selRow_)] = 1;
  if (selCol_ >= 0 && selCol_ < cols) keepC[static_cast<std::size_t>(selCol_)] = 1;
  rows_.clear();
  cols_.clear();
  for (int r = 0; r < rows; ++r)
    if (keepR[static_cast<std::size_t>(r)]) rows_.push_back(r);
  for (int c = 0; c < cols; ++c)
    if (keepC[static_cast<std::size_t>(c)]) cols_.push_back(c);
  clampWindow();
}

double AssignmentView::visibleRows() const { return std::max(1.0, rows_.size() / zoom_); }
double AssignmentView::visibleCols() const { return std::max(1.0, cols_.size() / zoom_); }

void AssignmentView::clampWindow() {
  firstRow_ = std::clamp(firstRow_, 0.0, std::max(0.0, rows_.size() - visibleRows()));
  firstCol_ = std::clamp(firstCol_, 0.0, std::max(0.0, cols_.size() - visibleCols()));
}

void AssignmentView::zoomAt(const QPointF& pos, double factor) {
  const QRectF g = gridRect();
  if (rows_.empty() || cols_.empty() || g.width() <= 0 || g.height() <= 0) return;
  // At most about 40 px a cell.
  const double maxZoom = std::max({1.0, rows_.size() * 40.0 / g.height(), cols_.size() * 40.0 / g.width()});
  const double fy = std::clamp((pos.y() - g.top()) / g.height(), 0.0, 1.0);
  const double fx = std::clamp((pos.x() - g.left()) / g.width(), 0.0, 1.0);
  const double atRow = firstRow_ + fy * visibleRows(), atCol = firstCol_ + fx * visibleCols();
  zoom_ = std::clamp(zoom_ * factor, 1.0, maxZoom);
  firstRow_ = atRow - fy * visibleRows();
  firstCol_ = atCol - fx * visibleCols();
  clampWindow();
  update();
}

void AssignmentView::resetZoom() {
  zoom_ = 1.0;
  firstRow_ = firstCol_ = 0;
  update();
}

void AssignmentView::showSelection() {
  const auto ri = std::find(rows_.begin(), rows_.end(), selRow_);
  const auto ci = std::find(cols_.begin(), cols_.end(), selCol_);
  if (ri != rows_.end()) {
    const double i = static_cast<double>(ri - rows_.begin());
    if (i < firstRow_ || i + 1 > firstRow_ + visibleRows()) firstRow_ = i + 0.5 - 0.5 * visibleRows();
  }
  if (ci != cols_.end()) {
    const double j = static_cast<double>(ci - cols_.begin());
    if (j < firstCol_ || j + 1 > firstCol_ + visibleCols()) firstCol_ = j + 0.5 - 0.5 * visibleCols();
  }
  clampWindow();
}

int AssignmentView::labelId(int r) const {
  return r >= 0 && r < static_cast<int>(model_.row_ids.size()) ? model_.row_ids[static_cast<std::size_t>(r)] : r;
}

QString AssignmentView::cellText(int r, int c) const {
  if (r < 0 || c < 0 || r >= static_cast<int>(model_.cost.size()) ||
      c >= static_cast<int>(model_.cost[static_cast<std::size_t>(r)].size()))
    return {};
  const double v = model_.cost[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
  const int chosen = r < static_cast<int>(model_.row_to_col.size()) ? model_.row_to_col[static_cast<std::size_t>(r)] : -1;
  QString s = QString("landmark %1 x feature %2: ").arg(labelId(r)).arg(c);
  if (!std::isfinite(v)) return s + "forbidden (spatial gate or Laplacian sign)";
  s += QString("cost %1 (leaving it unmatched: %2)").arg(v, 0, 'g', 4).arg(model_.unmatched_cost, 0, 'g', 4);
  if (chosen == c) s += "\nchosen by the assignment";
  else if (chosen >= 0) s += QString("\nthe landmark was matched with feature %1").arg(chosen);
  else s += "\nthe landmark was left unmatched";
  return s;
}

void AssignmentView::selectCell(int r, int c) {
  selRow_ = r;
  selCol_ = c;
  choose();
  showSelection();
  update();
}

QRectF AssignmentView::gridRect() const {
  // The row labels as wide as the widest id needs.
  int widest = 0;
  for (int r : rows_) widest = std::max(widest, fontMetrics().horizontalAdvance(QString::number(labelId(r))));
  const double left = std::max(40, widest + 8);
  const double top = 22 + fontMetrics().height();  // the title, then the column labels
  return QRectF(left, top, width() - left - 10, height() - top - 10);
}

std::pair<int, int> AssignmentView::cellAt(const QPoint& pos) const {
  const int rows = static_cast<int>(rows_.size());
  const int cols = static_cast<int>(cols_.size());
  const QRectF g = gridRect();
  if (!rows || !cols || !g.contains(pos)) return {-1, -1};
  const int c = static_cast<int>(std::floor(firstCol_ + (pos.x() - g.left()) / g.width() * visibleCols()));
  const int r = static_cast<int>(std::floor(firstRow_ + (pos.y() - g.top()) / g.height() * visibleRows()));
  return {rows_[static_cast<std::size_t>(std::clamp(r, 0, rows - 1))],
          cols_[static_cast<std::size_t>(std::clamp(c, 0, cols - 1))]};
}

void AssignmentView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), palette().window());
  const int allRows = static_cast<int>(model_.cost.size());
  const int allCols = allRows ? static_cast<int>(model_.cost[0].size()) : 0;
  const int rows = static_cast<int>(rows_.size()), cols = static_cast<int>(cols_.size());
  p.setPen(palette().text().color());
  const QString shown = gatedOnly_ && (rows < allRows || cols < allCols)
                            ? QString("cost matrix: %1 of %2 landmarks x %3 of %4 features (gated in, "
                                      "matched or selected)")
                                  .arg(rows).arg(allRows).arg(cols).arg(allCols)
                            : QString("cost matrix: %1 landmarks x %2 features").arg(allRows).arg(allCols);
  p.drawText(QRect(4, 2, width() - 8, 18), Qt::AlignLeft | Qt::AlignVCenter,
             shown + "; outlined = chosen, x = forbidden");
  if (!allRows || !allCols || !rows || !cols) {
    p.drawText(rect(), Qt::AlignCenter | Qt::TextWordWrap,
               allRows && allCols ? "no pair the gate allows at this frame"
               : allRows          ? "no features in this frame"
                                  : "no cost matrix for this frame:\nthe estimator reports no feature matching");
    return;
  }
  double lo = 1e300, hi = -1e300;
  for (int r : rows_)
    for (int c : cols_) {
      const double v = model_.cost[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  if (!(hi > lo)) hi = lo + 1;
  const QRectF g = gridRect();
  const double vr = visibleRows(), vc = visibleCols();
  const double cw = g.width() / vc, ch = g.height() / vr;
  // The window: shown rows i0..i1, columns j0..j1 (partly visible ones included).
  const int i0 = static_cast<int>(std::floor(firstRow_)), j0 = static_cast<int>(std::floor(firstCol_));
  const int i1 = std::min(rows, static_cast<int>(std::ceil(firstRow_ + vr)));
  const int j1 = std::min(cols, static_cast<int>(std::ceil(firstCol_ + vc)));
  auto cellRect = [&](int i, int j) {
    return QRectF(g.left() + (j - firstCol_) * cw, g.top() + (i - firstRow_) * ch, cw, ch);
  };
  p.save();
  p.setClipRect(g);
  for (int i = i0; i < i1; ++i)
    for (int j = j0; j < j1; ++j) {
      const double v = model_.cost[static_cast<std::size_t>(rows_[static_cast<std::size_t>(i)])]
                                  [static_cast<std::size_t>(cols_[static_cast<std::size_t>(j)])];
      const QRectF cell = cellRect(i, j);
      if (!std::isfinite(v)) {
        p.fillRect(cell, QColor(225, 225, 225));
        if (cw > 5 && ch > 5) {
          p.setPen(QColor(160, 160, 160));
          p.drawLine(cell.topLeft(), cell.bottomRight());
          p.drawLine(cell.topRight(), cell.bottomLeft());
        }
        continue;
      }
      const double t = (v - lo) / (hi - lo);  // 0 cheap .. 1 expensive
      p.fillRect(cell, QColor::fromHsvF(0.62 - 0.5 * t, 0.8, 0.35 + 0.6 * t));
    }
  auto colIndex = [&](int c) {
    const auto it = std::find(cols_.begin(), cols_.end(), c);
    return it == cols_.end() ? -1 : static_cast<int>(it - cols_.begin());
  };
  auto rowIndex = [&](int r) {
    const auto it = std::find(rows_.begin(), rows_.end(), r);
    return it == rows_.end() ? -1 : static_cast<int>(it - rows_.begin());
  };
  p.setBrush(Qt::NoBrush);
  for (int i = i0; i < i1; ++i) {
    const auto r = static_cast<std::size_t>(rows_[static_cast<std::size_t>(i)]);
    const int j = r < model_.row_to_col.size() ? colIndex(model_.row_to_col[r]) : -1;
    if (j < 0) continue;
    p.setPen(QPen(QColor(255, 255, 255), std::max(1.5, std::min(cw, ch) / 6)));
    p.drawRect(cellRect(i, j));
  }
  const int si = rowIndex(selRow_), sj = colIndex(selCol_);
  if (si >= 0 && sj >= 0) {
    p.setPen(QPen(QColor(255, 220, 0), 2.5));
    p.drawRect(cellRect(si, sj));
  }
  p.restore();
  // Labels where they fit: every `step`-th row (landmark id) and column (feature index).
  p.setPen(palette().text().color());
  const QFontMetrics fm = fontMetrics();
  const int rstep = std::max(1, static_cast<int>(std::ceil(fm.height() / std::max(ch, 1e-3))));
  for (int i = i0; i < i1; ++i) {
    if (i % rstep) continue;
    const QRectF cell = cellRect(i, 0);
    const double y = cell.center().y();
    if (y < g.top() || y > g.bottom()) continue;
    p.drawText(QRectF(0, y - fm.height() / 2.0, g.left() - 4, fm.height()), Qt::AlignRight | Qt::AlignVCenter,
               QString::number(labelId(rows_[static_cast<std::size_t>(i)])));
  }
  const int widest = fm.horizontalAdvance(QString::number(cols_.back())) + 6;
  const int cstep = std::max(1, static_cast<int>(std::ceil(widest / std::max(cw, 1e-3))));
  for (int j = j0; j < j1; ++j) {
    if (j % cstep) continue;
    const double x = cellRect(0, j).center().x();
    if (x < g.left() || x > g.right()) continue;
    p.drawText(QRectF(x - widest / 2.0, g.top() - fm.height() - 1, widest, fm.height()), Qt::AlignCenter,
               QString::number(cols_[static_cast<std::size_t>(j)]));
  }
  if (zoom_ > 1.0) {
    p.drawText(QRect(4, height() - 10, width() - 8, 10), Qt::AlignRight | Qt::AlignVCenter,
               QString("x%1 (double click fits)").arg(zoom_, 0, 'f', 1));
  }
}

void AssignmentView::mousePressEvent(QMouseEvent* e) {
  dragging_ = false;
  dragFrom_ = e->localPos();
  const auto [r, c] = cellAt(e->pos());
  if (r < 0 || e->button() != Qt::LeftButton) return;
  selRow_ = r;  // no scrolling: the cell is under the cursor
  selCol_ = c;
  choose();
  update();
  emit cellClicked(r, c);
}

void AssignmentView::mouseMoveEvent(QMouseEvent* e) {
  if (e->buttons() != Qt::NoButton && zoom_ > 1.0) {
    // A drag pans the zoomed window.
    const QPointF d = e->localPos() - dragFrom_;
    if (!dragging_ && d.manhattanLength() < 4) return;
    dragging_ = true;
    const QRectF g = gridRect();
    firstCol_ -= d.x() / g.width() * visibleCols();
    firstRow_ -= d.y() / g.height() * visibleRows();
    dragFrom_ = e->localPos();
    clampWindow();
    update();
    return;
  }
  const auto [r, c] = cellAt(e->pos());
  if (r < 0) QToolTip::hideText();
  else QToolTip::showText(e->globalPos(), cellText(r, c), this);
}

void AssignmentView::mouseReleaseEvent(QMouseEvent*) { dragging_ = false; }

void AssignmentView::mouseDoubleClickEvent(QMouseEvent*) { resetZoom(); }

void AssignmentView::wheelEvent(QWheelEvent* e) {
  const double steps = e->angleDelta().y() / 120.0;
  if (steps == 0) return;
  zoomAt(e->position(), std::pow(1.25, steps));
  e->accept();
}

}  // namespace monoscope::widgets
