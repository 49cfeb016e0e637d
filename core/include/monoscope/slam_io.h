// The SLAM run's output files, as text onto streams the caller opened (monoscope-cli slam; the
// GUI export can reuse them).
//
//   writeSlamMap(os, "best particle", run.map);                 // map.txt and its kin
//   writeSlamLandmarkErrorsCsv(os, run.map, ev.reference_map, ev.map_errors_m, &refined);
//   std::vector<std::size_t> lead = slamIslandLeaders(runner.filter());   // island_K.tum
//
// Formats: docs/slam.md ("Output files"). The stream's precision is the caller's.
#pragma once

#include <cstddef>
#include <ostream>
#include <string>
#include <vector>

#include "monoscope/slam_filter.h"
#include "monoscope/slam_map.h"

namespace monoscope {

// A map: a comment line naming `what`, then per landmark
// "id x y z cxx cxy cxz cyy cyz czz observations" (m, m^2).
void writeSlamMap(std::ostream& os, const std::string& what, const std::vector<SlamLandmark>& map);

// Camera logs' landmark_errors.csv: per landmark of map with a reference in ref (by id), its
// estimate, the reference and its error; errors_m (and refined_errors_m when given) in map
// order over those landmarks, as landmarkErrors3d lists them.
void writeSlamLandmarkErrorsCsv(std::ostream& os, const std::vector<SlamLandmark>& map,
                                const std::vector<SlamLandmark>& ref,
                                const std::vector<double>& errors_m,
                                const std::vector<double>* refined_errors_m);

// Per island (slam_islands), the particle with the largest weight now; the particle count
// for an island without particles.
std::vector<std::size_t> slamIslandLeaders(const SlamFilter& f);

}  // namespace monoscope
