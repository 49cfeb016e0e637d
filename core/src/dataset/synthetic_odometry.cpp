// Synthetic odometry for logs that have none (data_odometry_from_truth).
#include <cstdio>

#include "dataset/readers_common.h"
#include "monoscope/error.h"
#include "monoscope/simulator.h"

namespace monoscope::detail {

void odometryFromTruth(MemoryDataset& ds, const DatasetOptions& o, const std::string& source,
                       const std::string& what, const std::string& truthFile) {
  if (!o.data_odometry_from_truth)
    throw Error(source + ": " + what +
                " has no odometry: set parameter 'data_odometry_from_truth' = true to make a "
                "synthetic one from the ground truth (" + truthFile + ")");
  std::vector<Pose2> truth;
  truth.reserve(ds.frames.size());
  for (std::size_t k = 0; k < ds.frames.size(); ++k) {
    const Frame& f = ds.frames[k];
    if (!f.ground_truth)
      throw Error(truthFile + ": no ground-truth pose for frame " + std::to_string(k) +
                  ": 'data_odometry_from_truth' needs one at every frame");
    truth.push_back(*f.ground_truth);
  }
  // The simulator's own odometry model, so that real and simulated runs share it bit for bit.
  SimulatorOptions so;
  so.motion = o.motion;
  so.sim_turn_scale = o.odometry_turn_scale;
  so.sim_drift_rad_per_m = o.odometry_drift_rad_per_m;
  so.sim_odometry_noise = true;
  so.seed = o.seed;
  const std::vector<Pose2> odo = makeOdometry(so, truth);
  for (std::size_t k = 0; k < ds.frames.size(); ++k) ds.frames[k].odometry = odo[k];
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "synthetic (data_odometry_from_truth: ground-truth steps, %s model, turn scale "
                "%.6g, drift %.6g rad/m, seed %llu)",
                o.motion.motion_model.c_str(), o.odometry_turn_scale, o.odometry_drift_rad_per_m,
                static_cast<unsigned long long>(o.seed));
  ds.info_.odometry_synthetic = true;
  ds.info_.odometry_source = buf;
  ds.info_.name += " (synthetic odometry)";
  ds.warning_list.push_back(source + ": the odometry is " + ds.info_.odometry_source);
}

}  // namespace monoscope::detail
