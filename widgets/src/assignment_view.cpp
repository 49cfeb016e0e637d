#include "monoscope_widgets/assignment_view.h"

#include <algorithm>
#include <cmath>

#include <QMouseEvent>
#include <QPainter>

namespace monoscope::widgets {

AssignmentView::AssignmentView(QWidget* parent) : QWidget(parent) { setMinimumSize(160, 120); }

void AssignmentView::setModel(AssignmentViewModel m) {
  model_ = std::move(m);
  update();
}

void AssignmentView::selectCell(int r, int c) {
  selRow_ = r;
  selCol_ = c;
  update();
}

QRectF AssignmentView::gridRect() const { return QRectF(40, 24, width() - 50, height() - 34); }

std::pair<int, int> AssignmentView::cellAt(const QPoint& pos) const {
  const int rows = static_cast<int>(model_.cost.size());
  const int cols = rows ? static_cast<int>(model_.cost[0].size()) : 0;
  const QRectF g = gridRect();
  if (!rows || !cols || !g.contains(pos)) return {-1, -1};
  const int c = static_cast<int>((pos.x() - g.left()) / g.width() * cols);
  const int r = static_cast<int>((pos.y() - g.top()) / g.height() * rows);
  return {std::clamp(r, 0, rows - 1), std::clamp(c, 0, cols - 1)};
}

void AssignmentView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), palette().window());
  const int rows = static_cast<int>(model_.cost.size());
  const int cols = rows ? static_cast<int>(model_.cost[0].size()) : 0;
  p.setPen(palette().text().color());
  p.drawText(QRect(4, 2, width() - 8, 18), Qt::AlignLeft | Qt::AlignVCenter,
             QString("cost matrix: %1 landmarks x %2 features; outlined = chosen, x = forbidden")
                 .arg(rows).arg(cols));
  if (!rows || !cols) {
    p.drawText(rect(), Qt::AlignCenter | Qt::TextWordWrap,
               rows ? "no features in this frame"
                    : "no cost matrix for this frame:\nthe estimator reports no feature matching");
    return;
  }
  double lo = 1e300, hi = -1e300;
  for (const auto& r : model_.cost)
    for (double v : r)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  if (!(hi > lo)) hi = lo + 1;
  const QRectF g = gridRect();
  const double cw = g.width() / cols, ch = g.height() / rows;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double v = model_.cost[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
      const QRectF cell(g.left() + c * cw, g.top() + r * ch, cw, ch);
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
  p.setBrush(Qt::NoBrush);
  for (int r = 0; r < rows && r < static_cast<int>(model_.row_to_col.size()); ++r) {
    const int c = model_.row_to_col[static_cast<std::size_t>(r)];
    if (c < 0 || c >= cols) continue;
    p.setPen(QPen(QColor(255, 255, 255), std::max(1.5, std::min(cw, ch) / 6)));
    p.drawRect(QRectF(g.left() + c * cw, g.top() + r * ch, cw, ch));
  }
  if (selRow_ >= 0 && selCol_ >= 0 && selRow_ < rows && selCol_ < cols) {
    p.setPen(QPen(QColor(255, 220, 0), 2.5));
    p.drawRect(QRectF(g.left() + selCol_ * cw, g.top() + selRow_ * ch, cw, ch));
  }
  p.setPen(palette().text().color());
  const int step = std::max(1, static_cast<int>(14 / std::max(ch, 1e-3)));
  for (int r = 0; r < rows; r += step) {
    const int id = r < static_cast<int>(model_.row_ids.size()) ? model_.row_ids[static_cast<std::size_t>(r)] : r;
    p.drawText(QRectF(0, g.top() + r * ch, 36, std::max(ch, 12.0)), Qt::AlignRight | Qt::AlignVCenter,
               QString::number(id));
  }
}

void AssignmentView::mousePressEvent(QMouseEvent* e) {
  const auto [r, c] = cellAt(e->pos());
  if (r < 0) return;
  selectCell(r, c);
  emit cellClicked(r, c);
}

}  // namespace monoscope::widgets
