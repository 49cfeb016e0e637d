// VTK chart views (vtkChartXY in a vtkContextActor inside a VtkView):
// * ParticleHistogramView: weighted x, y and beta marginals of a particle set, the weights
//   themselves (sorted), and N_eff/N over time.
// * DepthHistogramView: the depth-hypothesis histogram of one landmark candidate (Davison's
//   initialization), updating each frame until the candidate becomes a landmark.
// * SeriesView: named series over time (e.g. the odometry-correction estimate s, d), in one
//   chart or in panels stacked top to bottom.
// Each takes a small model struct; the main window fills it from core's per-frame results.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "monoscope/geometry.h"
#include "monoscope_widgets/vtk_view.h"

class vtkChartXY;
class vtkChartMatrix;
class vtkContextActor;
class vtkTextActor;

namespace monoscope::widgets {

struct ParticleHistogramModel {
  std::vector<Pose2> particles;
  std::vector<double> weights;        // any positive scale; empty = uniform
  std::vector<double> neff_fraction;  // N_eff/N per frame so far (index = frame)
  long current_frame = -1;
  bool has_truth = false;
  Pose2 truth;                        // drawn as a marker on the marginals (red)
  int bins = 40;
  // Shown, centred, instead of empty axes when there are no particles (what is missing).
  std::string empty_message;
};

// Weighted histogram of `values` over [lo, hi] in `bins` bins, normalised to sum 1.
std::vector<double> weightedHistogram(const std::vector<double>& values,
                                      const std::vector<double>& weights, double lo, double hi,
                                      int bins);

class ParticleHistogramView : public VtkView {
  Q_OBJECT
 public:
  explicit ParticleHistogramView(QWidget* parent = nullptr);
  ~ParticleHistogramView() override;
  void setModel(ParticleHistogramModel m);
  const ParticleHistogramModel& model() const { return model_; }

 protected:
  void rebuildScene() override;

 private:
  ParticleHistogramModel model_;
  std::array<vtkSmartPointer<vtkChartXY>, 4> charts_;
  vtkNew<vtkContextActor> actor_;
  vtkNew<vtkTextActor> message_;
};

struct DepthHistogramModel {
  std::string title;                // e.g. "candidate 17 (frame 42)"
  std::vector<double> depths_m;     // hypothesis depths along the ray
  std::vector<double> weights;      // their probabilities
  std::vector<bool> pruned;         // hypotheses pruned so far (drawn grey)
  bool converted = false;           // became a Gaussian landmark
  double mean_m = 0, sigma_m = 0;
  // Shown, centred, instead of empty axes when there is no histogram (what is missing).
  std::string empty_message;
};

class DepthHistogramView : public VtkView {
  Q_OBJECT
 public:
  explicit DepthHistogramView(QWidget* parent = nullptr);
  ~DepthHistogramView() override;
  void setModel(DepthHistogramModel m);
  const DepthHistogramModel& model() const { return model_; }

 protected:
  void rebuildScene() override;

 private:
  DepthHistogramModel model_;
  vtkNew<vtkChartXY> chart_;
  vtkNew<vtkContextActor> actor_;
  vtkNew<vtkTextActor> message_;
};

struct Series {
  std::string name;
  std::vector<double> t, v;
  unsigned char r = 30, g = 80, b = 200;
  int panel = 0;  // the chart it is drawn in (panels are stacked top to bottom)
};
// Without any series the view shows only the title, centred (e.g. "no odometry correction in
// this run").
struct SeriesModel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  // The y label of panel i >= 1 (panel 0 uses y_label); one panel unless series use more.
  std::vector<std::string> panel_y_labels;
  double cursor_t = 0;  // current time, drawn as a vertical line in every panel
  bool has_cursor = false;
};

class SeriesView : public VtkView {
  Q_OBJECT
 public:
  explicit SeriesView(QWidget* parent = nullptr);
  ~SeriesView() override;
  void setModel(SeriesModel m);
  const SeriesModel& model() const { return model_; }
  // The time (x) under a widget position in panel 0, or NaN outside the plot.
  double timeAt(const QPoint& pos) const;

 signals:
  // A click in a plot: the time under it (the window seeks there).
  void timeClicked(double t);

 protected:
  void rebuildScene() override;
  void mousePressEvent(QMouseEvent* e) override;

 private:
  SeriesModel model_;
  vtkNew<vtkChartXY> chart_;  // panel 0
  std::vector<vtkSmartPointer<vtkChartXY>> more_;  // panels 1, 2, ...
  vtkNew<vtkContextActor> actor_;
  vtkNew<vtkTextActor> message_;  // the title, centred, when there is no series at all
};

}  // namespace monoscope::widgets
