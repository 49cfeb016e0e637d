// The map view: particles (with headings), landmarks with their covariance ellipses (1-sigma
// and 3-sigma; 3-D ellipsoids are drawn as their horizontal section), candidate landmarks, a
// second point set (e.g. the bundle-adjusted map, teal) and trajectories (odometry,
// estimate, ground truth, refined), over a metric grid with a scale bar. 2-D top view by
// default (a left drag pans, the wheel zooms; it never tilts); set3d(true) tilts the camera to
// show landmark heights (a left drag then rotates). The camera keeps the user's zoom and pan
// across frames; fit() frames the whole log again, setFollow(true) keeps the robot centred.
// Layers (layerNames()) can be hidden one by one: the window's legend toggles them. Hovering
// a landmark shows its id (and, in SLAM with the log's map, its error; a line joins each
// estimated landmark to its true one).
// World frame, metres.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <QString>

#include "monoscope/geometry.h"
#include "monoscope_widgets/vtk_view.h"

class vtkActor;
class vtkLegendScaleActor;
class vtkPolyData;

namespace monoscope::widgets {

class MapInteractorStyle;

struct MapLandmark {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // zero = known exactly (a given map)
  int id = -1;
  bool matched = false;  // observed this frame
  // An estimated landmark's true counterpart (SLAM with the log's map): a line from the
  // estimate to it (in the "true map" layer) and the error in the hover text.
  bool has_truth = false;
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();
  int truth_id = -1;
  bool truth_by_id = true;  // false: the nearest true landmark (the estimator's ids are its own)
};

struct MapTrajectory {
  std::string name;  // "odometry", "estimate", "ground truth"
  std::vector<Pose2> poses;
  unsigned char r = 0, g = 0, b = 0;
};

struct MapModel {
  std::vector<Pose2> particles;
  std::vector<double> weights;  // optional; the heaviest particles are drawn darker
  std::vector<MapLandmark> landmarks;
  std::vector<Eigen::Vector3d> candidates;  // e.g. candidate means; drawn as small crosses
  std::vector<Eigen::Vector3d> refined_landmarks;  // e.g. the bundle-adjusted map; small teal dots
  std::vector<Eigen::Vector3d> smoothed_landmarks;  // e.g. the smoothed map; small purple dots
  // The log's true map when the estimator builds its own (SLAM): grey diamonds, so that the
  // estimated map's error shows.
  std::vector<MapLandmark> true_landmarks;
  std::vector<MapTrajectory> trajectories;
  bool has_estimate = false;
  Pose2 estimate;
  // Fixed bounds (min x, max x, min y, max y); empty = fit to the data.
  std::vector<double> bounds;
};

class MapView : public VtkView {
  Q_OBJECT
 public:
  explicit MapView(QWidget* parent = nullptr);
  ~MapView() override;
  void setModel(MapModel m);
  const MapModel& model() const { return model_; }
  void set3d(bool on);
  bool is3d() const { return threeD_; }
  // Frames the whole log again and keeps doing so (until the user zooms or pans).
  void fit();
  bool autoFit() const { return autoFit_; }
  // Keeps the estimate at the centre at the user's zoom.
  void setFollow(bool on);
  bool following() const { return follow_; }
  // The layers, in legend order: "ground truth", "odometry", "estimate", "smoothed",
  // "refined", "particles", "landmarks", "candidates", "ellipses", "true map", "grid".
  static const std::vector<std::string>& layerNames();
  void setLayerVisible(const std::string& layer, bool on);
  bool layerVisible(const std::string& layer) const;
  // The camera (tests): the parallel scale (half the view's height, m), the focal point, the
  // direction of projection.
  double cameraScale() const;
  std::array<double, 3> cameraFocus() const;
  std::array<double, 3> cameraDirection() const;
  // The layer's colour (legend swatches).
  static void layerColour(const std::string& layer, unsigned char rgb[3]);
  // What hovering at `pos` (widget pixels) shows: the nearest shown landmark (estimated or
  // true) within 8 px, its id, position, standard deviations and error; "" when none.
  QString hoverText(const QPoint& pos) const;

 protected:
  void rebuildScene() override;
  void mouseMoveEvent(QMouseEvent* e) override;

 private:
  void placeCamera(double x0, double x1, double y0, double y1);
  MapModel model_;
  bool threeD_ = false;
  bool autoFit_ = true;   // frame the log on every rebuild (until the user moves the camera)
  bool follow_ = false;
  std::vector<std::string> hidden_;  // hidden layers
  vtkNew<vtkPolyData> particles_, landmarks_, ellipses_, trajectories_, estimate_, candidates_,
      refined_, smoothed_, truth_, grid_;
  vtkNew<vtkActor> particleActor_, landmarkActor_, ellipseActor_, trajectoryActor_,
      estimateActor_, candidateActor_, refinedActor_, smoothedActor_, truthActor_, gridActor_;
  vtkSmartPointer<vtkLegendScaleActor> scale_;
  vtkSmartPointer<MapInteractorStyle> style_;
};

// Points of the ellipse {p : (p-c)^T C^-1 (p-c) = k^2} of a 2x2 covariance, `n` samples.
std::vector<Eigen::Vector2d> covarianceEllipse(const Eigen::Vector2d& c, const Eigen::Matrix2d& C,
                                               double k, int n = 48);

}  // namespace monoscope::widgets
