// The assignment view: the cost matrix as a heat map (rows = landmark predictions, columns =
// features; darker = cheaper), forbidden cells (gate or Laplacian sign) crossed out, the chosen
// assignment outlined. Clicking a cell emits cellClicked(row, col) so the image view can
// highlight the pair. By default only the rows and columns that matter are shown: those with
// a pair the gate allows, the matched ones and the selected ones (setGatedOnly(false): all);
// row labels get the width their ids need.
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
  QSize sizeHint() const override { return {480, 360}; }
  // The cell (model indices) under a widget position, or (-1, -1).
  std::pair<int, int> cellAt(const QPoint& pos) const;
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

 private:
  QRectF gridRect() const;
  void choose();  // fills rows_ and cols_
  AssignmentViewModel model_;
  int selRow_ = -1, selCol_ = -1;
  bool gatedOnly_ = true;
  std::vector<int> rows_, cols_;
};

}  // namespace monoscope::widgets
