// The estimate types both particle filters (MCL, localization.h; FastSLAM, slam.h) share, and
// the per-frame callback's verdict of their whole-log runs (runLocalization, runSlam).
//
//   std::vector<double> w = ...;                        // normalised weights, one per pose
//   PoseEstimate e = weightedPoseEstimate(poses, w);    // mean and covariance of the cloud
//
// The heading's mean is circular (atan2 of the weighted sines and cosines, in [0, 2 pi)); the
// covariance is that of (x, y, wrapPi(beta - mean)).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "monoscope/geometry.h"

namespace monoscope {

struct PoseEstimate {
  Pose2 mean;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // (x, y, wrapPi(beta - mean)): m^2, rad^2
};

// What a run's per-frame callback returns (Ceres's CallbackReturnType): go on, or end the run
// after the frame it was given. The run's summary then says it stopped (stopped, frames).
enum class RunControl { Continue, Stop };

// The weighted mean and covariance of poses (w normalised, same length; empty: the default).
PoseEstimate weightedPoseEstimate(const std::vector<Pose2>& poses, const std::vector<double>& w);

}  // namespace monoscope
