// The estimate types both particle filters (MCL, localization.h; FastSLAM, slam.h) share.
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

// The weighted mean and covariance of poses (w normalised, same length; empty: the default).
PoseEstimate weightedPoseEstimate(const std::vector<Pose2>& poses, const std::vector<double>& w);

}  // namespace monoscope
