// The assignment view: the cost matrix as a heat map (rows = landmark predictions, columns =
// features; darker = cheaper), forbidden cells (gate or Laplacian sign) crossed out, the chosen
// assignment outlined. Clicking a cell emits cellClicked(row, col) so the image view can
// highlight the pair. By default only the rows and columns that matter are shown: those with
// a pair the gate allows, the matched ones and the selected ones (setGatedOnly(false): all);
// row labels get the width their ids need, column labels (feature indices) are drawn where
// they fit. The wheel zooms about the cursor, a drag pans, a double click fits again; hovering
// a cell tells its landmark, feature and cost.
#pragma once

#include <vector>

#include <QWidget>

namespace monoscope::widgets {

struct AssignmentViewModel {
  std::vector<std::vector<double>> cost;  // rows x cols; +inf = forbidden
  std::vector<int> row_to_col;            // chosen column per row, -1 unmatched
  std::vector<int> row_ids;               // landmark id per row (labels); optional
  double unmatched_cost = 0;              // the cost of leaving a row/column unmatched
};

class AssignmentView : public QWidget {
  Q_OBJECT
 public:
  explicit AssignmentView(QWidget* parent = nullptr);
  void setModel(AssignmentViewModel m);
  const AssignmentViewModel& model() const { return model_; }
  void selectCell(int row, int col);
  std::pair<int, int> selectedCell() const { return {selRow_, selCol_}; }
  QSize sizeHint() const override { return {480, 360}; }
  // The cell (model indices) under a widget position, or (-1, -1).
  std::pair<int, int> cellAt(const QPoint& pos) const;
  // Zoom (1 = every shown row and column fits) about a widget point; resetZoom() fits again.
  // A selected cell outside the zoomed window is scrolled into it.
  void zoomAt(const QPointF& pos, double factor);
  void resetZoom();
  double zoom() const { return zoom_; }
  // How many shown rows / columns are in the window at the current zoom (fractional).
  double visibleRows() const;
  double visibleCols() const;
  // The text shown when hovering the cell (model indices): landmark, feature, cost, outcome.
  QString cellText(int row, int col) const;
  void setGatedOnly(bool on);
  bool gatedOnly() const { return gatedOnly_; }
  // The model rows and columns shown, in order.
  const std::vector<int>& shownRows() const { return rows_; }
  const std::vector<int>& shownCols() const { return cols_; }

 signals:
  void cellClicked(int row, int col);

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void mouseDoubleClickEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;

 private:
  QRectF gridRect() const;
  void choose();  // fills rows_ and cols_
  void clampWindow();
  void showSelection();  // scrolls the selected cell into the window
  int labelId(int row) const;
  AssignmentViewModel model_;
  int selRow_ = -1, selCol_ = -1;
  bool gatedOnly_ = true;
  std::vector<int> rows_, cols_;
  double zoom_ = 1.0;
  double firstRow_ = 0, firstCol_ = 0;  // the window's top-left, in shown rows / columns
  bool dragging_ = false;
  QPointF dragFrom_;
};

}  // namespace monoscope::widgets
