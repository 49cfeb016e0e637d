#include "monoscope_widgets/assignment_view.h"

#include <algorithm>
#include <cmath>

#include <QMouseEvent>
#include <QPainter>

namespace monoscope::widgets {

AssignmentView::AssignmentView(QWidget* parent) : QWidget(parent) { setMinimumSize(160, 120); }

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
}

void AssignmentView::selectCell(int r, int c) {
  selRow_ = r;
  selCol_ = c;
  choose();
  update();
}

QRectF AssignmentView::gridRect() const {
  // The row labels as wide as the widest id needs.
  int widest = 0;
  for (int r : rows_) {
    const int id = r < static_cast<int>(model_.row_ids.size()) ? model_.row_ids[static_cast<std::size_t>(r)] : r;
    widest = std::max(widest, fontMetrics().horizontalAdvance(QString::number(id)));
  }
  const double left = std::max(40, widest + 8);
  return QRectF(left, 24, width() - left - 10, height() - 34);
}

std::pair<int, int> AssignmentView::cellAt(const QPoint& pos) const {
  const int rows = static_cast<int>(rows_.size());
  const int cols = static_cast<int>(cols_.size());
  const QRectF g = gridRect();
  if (!rows || !cols || !g.contains(pos)) return {-1, -1};
  const int c = static_cast<int>((pos.x() - g.left()) / g.width() * cols);
  const int r = static_cast<int>((pos.y() - g.top()) / g.height() * rows);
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
  const double cw = g.width() / cols, ch = g.height() / rows;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      const double v = model_.cost[static_cast<std::size_t>(rows_[static_cast<std::size_t>(i)])]
                                  [static_cast<std::size_t>(cols_[static_cast<std::size_t>(j)])];
      const QRectF cell(g.left() + j * cw, g.top() + i * ch, cw, ch);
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
  for (int i = 0; i < rows; ++i) {
    const auto r = static_cast<std::size_t>(rows_[static_cast<std::size_t>(i)]);
    const int j = r < model_.row_to_col.size() ? colIndex(model_.row_to_col[r]) : -1;
    if (j < 0) continue;
    p.setPen(QPen(QColor(255, 255, 255), std::max(1.5, std::min(cw, ch) / 6)));
    p.drawRect(QRectF(g.left() + j * cw, g.top() + i * ch, cw, ch));
  }
  const int si = rowIndex(selRow_), sj = colIndex(selCol_);
  if (si >= 0 && sj >= 0) {
    p.setPen(QPen(QColor(255, 220, 0), 2.5));
    p.drawRect(QRectF(g.left() + sj * cw, g.top() + si * ch, cw, ch));
  }
  p.setPen(palette().text().color());
  const int step = std::max(1, static_cast<int>(14 / std::max(ch, 1e-3)));
  for (int i = 0; i < rows; i += step) {
    const int r = rows_[static_cast<std::size_t>(i)];
    const int id = r < static_cast<int>(model_.row_ids.size()) ? model_.row_ids[static_cast<std::size_t>(r)] : r;
    p.drawText(QRectF(0, g.top() + i * ch, g.left() - 4, std::max(ch, 12.0)), Qt::AlignRight | Qt::AlignVCenter,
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
