// The image view (QPainter, so it works without GL): the frame's image with
//  * SURF keypoints: a circle of the keypoint's scale and a line for its orientation
//    (upright keypoints have no line); colour by Laplacian sign;
//  * predicted landmark projections with their uncertainty ellipses (1 and 3 sigma), grey
//    when the matcher left the landmark unmatched (unseen this frame);
//  * the assignment: lines from feature to landmark coloured by outcome (matched green, new
//    candidate orange, unmatched grey, gated out red dashed to the best forbidden landmark);
//  * optionally a comparison matcher's choices (nearest neighbour, ratio test) in magenta;
//  * hover or click a feature to see its cost row and why it was or wasn't matched.
// Only the predictions inside the image are drawn. Each outcome can be hidden
// (setOutcomeVisible); the caption counts the features per outcome. The wheel zooms about the
// cursor, a drag from an empty spot pans, a double click fits the image again.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <QImage>
#include <QWidget>

namespace monoscope::widgets {

enum class FeatureOutcome { Matched, NewCandidate, Unmatched, GatedOut };

struct ImageFeature {
  double x = 0, y = 0;    // px
  double size = 0;        // px (cv::KeyPoint::size: diameter)
  double angle_deg = -1;  // cv::KeyPoint::angle; < 0 = upright
  int sign = 0;           // Laplacian sign (+1/-1), 0 unknown
};

struct ImagePrediction {
  double x = 0, y = 0;                                  // px
  Eigen::Matrix2d cov = Eigen::Matrix2d::Identity();   // px^2
  int landmark_id = -1;
  bool matched = true;  // false: the matcher left its landmark unmatched (drawn grey)
};

struct ImageViewModel {
  QImage image;
  std::vector<ImageFeature> features;
  std::vector<ImagePrediction> predictions;
  // Per feature: its outcome and, for matched ones, the prediction index (else -1).
  std::vector<FeatureOutcome> outcome;
  std::vector<int> matched_prediction;
  // Per feature: the cheapest prediction the gate forbade (-1 if none), for "gated out" lines.
  std::vector<int> best_gated_prediction;
  // Cost matrix rows = predictions, cols = features; +inf = forbidden. May be empty.
  std::vector<std::vector<double>> cost;
  // A comparison matcher's pairs (feature, prediction), and its name ("nn", "ratio").
  std::vector<std::pair<int, int>> comparison;
  std::string comparison_name;
  std::string caption;  // e.g. "frame 42  t = 12.5 s"
};

class ImageView : public QWidget {
  Q_OBJECT
 public:
  explicit ImageView(QWidget* parent = nullptr);
  void setModel(ImageViewModel m);
  const ImageViewModel& model() const { return model_; }
  void setShowComparison(bool on);
  bool showComparison() const { return showComparison_; }
  // Highlights a feature / a (prediction, feature) pair (from the assignment view).
  void selectFeature(int feature);
  void selectPair(int prediction, int feature);
  int selectedFeature() const { return selected_; }
  // The text shown for a feature: its cost row and why it was or wasn't matched.
  QString explainFeature(int feature) const;
  QSize sizeHint() const override { return {640, 480}; }
  // Features of one outcome (and their lines) shown or hidden.
  void setOutcomeVisible(FeatureOutcome o, bool on);
  bool outcomeVisible(FeatureOutcome o) const { return !hidden_[static_cast<int>(o)]; }
  // Features with outcome o in the current model.
  int outcomeCount(FeatureOutcome o) const;
  // Zoom (1 = the image fits the view) about a widget point; resetView() fits again.
  void zoomAt(const QPointF& widgetPos, double factor);
  void resetView();
  double zoom() const { return zoom_; }
  // Image pixel -> widget position, with the current zoom and pan.
  QPointF toWidget(const QPointF& imagePx) const { return imageToWidget().map(imagePx); }

 signals:
  void featureSelected(int feature);
  void featureHovered(int feature);

 protected:
  void paintEvent(QPaintEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void mouseDoubleClickEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;

 private:
  QTransform imageToWidget() const;
  int featureAt(const QPointF& widgetPos) const;
  bool featureShown(std::size_t f) const;
  ImageViewModel model_;
  bool hidden_[4] = {false, false, false, false};
  double zoom_ = 1.0;
  QPointF pan_;          // widget px added to the fitted placement
  bool panning_ = false;
  QPointF panFrom_;
  bool showComparison_ = false;
  int selected_ = -1;
  int selectedPrediction_ = -1;
};

// Bearing-only logs (MRCLAM): measured and predicted bearings across the field of view.
struct BearingStripModel {
  double fov_half_rad = 0.6;
  std::vector<double> measured;    // rad, + = left
  std::vector<int> measured_id;    // barcode / landmark id (-1 unknown)
  std::vector<double> predicted;   // rad
  std::vector<int> predicted_id;
  std::vector<std::pair<int, int>> pairs;  // (measured index, predicted index)
};

class BearingStrip : public QWidget {
  Q_OBJECT
 public:
  explicit BearingStrip(QWidget* parent = nullptr);
  void setModel(BearingStripModel m);
  const BearingStripModel& model() const { return model_; }
  QSize sizeHint() const override { return {640, 90}; }

 protected:
  void paintEvent(QPaintEvent*) override;

 private:
  BearingStripModel model_;
};

}  // namespace monoscope::widgets
