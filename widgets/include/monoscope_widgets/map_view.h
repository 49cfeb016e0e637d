// The map view: particles (with headings), landmarks with their covariance ellipses (1-sigma
// and 3-sigma; 3-D ellipsoids are drawn as their horizontal section), candidate landmarks, a
// second point set (e.g. the bundle-adjusted map, teal) and trajectories (odometry,
// estimate, ground truth, refined). 2-D top view by default; set3d(true) tilts
// the camera to show landmark heights. World frame, metres.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "monoscope/geometry.h"
#include "monoscope_widgets/vtk_view.h"

class vtkActor;
class vtkPolyData;

namespace monoscope::widgets {

struct MapLandmark {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // zero = known exactly (a given map)
  int id = -1;
  bool matched = false;  // observed this frame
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

 protected:
  void rebuildScene() override;

 private:
  MapModel model_;
  bool threeD_ = false;
  vtkNew<vtkPolyData> particles_, landmarks_, ellipses_, trajectories_, estimate_, candidates_,
      refined_, smoothed_;
  vtkNew<vtkActor> particleActor_, landmarkActor_, ellipseActor_, trajectoryActor_,
      estimateActor_, candidateActor_, refinedActor_, smoothedActor_;
};

// Points of the ellipse {p : (p-c)^T C^-1 (p-c) = k^2} of a 2x2 covariance, `n` samples.
std::vector<Eigen::Vector2d> covarianceEllipse(const Eigen::Vector2d& c, const Eigen::Matrix2d& C,
                                               double k, int n = 48);

}  // namespace monoscope::widgets
