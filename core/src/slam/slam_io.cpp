// The SLAM run's output files (slam_io.h).
#include "monoscope/slam_io.h"

#include <algorithm>

namespace monoscope {

void writeSlamMap(std::ostream& m, const std::string& what, const std::vector<SlamLandmark>& map) {
  m << "# monoscope slam map (" << what << "): id x y z cxx cxy cxz cyy cyz czz observations\n";
  for (const auto& l : map)
    m << l.id << ' ' << l.mean.x() << ' ' << l.mean.y() << ' ' << l.mean.z() << ' '
      << l.cov(0, 0) << ' ' << l.cov(0, 1) << ' ' << l.cov(0, 2) << ' ' << l.cov(1, 1) << ' '
      << l.cov(1, 2) << ' ' << l.cov(2, 2) << ' ' << l.observations << '\n';
}

void writeSlamLandmarkErrorsCsv(std::ostream& le, const std::vector<SlamLandmark>& map,
                                const std::vector<SlamLandmark>& ref,
                                const std::vector<double>& e, const std::vector<double>* e2) {
  le << "id,observations,x,y,z,ref_x,ref_y,ref_z,error_m" << (e2 ? ",refined_error_m" : "")
     << "\n";
  std::vector<const SlamLandmark*> refById;
  for (const auto& l : ref) {
    if (refById.size() <= static_cast<std::size_t>(l.id)) refById.resize(l.id + 1u);
    refById[static_cast<std::size_t>(l.id)] = &l;
  }
  std::size_t q = 0;
  for (const auto& l : map) {
    if (static_cast<std::size_t>(l.id) >= refById.size() || !refById[l.id]) continue;
    const SlamLandmark& r = *refById[static_cast<std::size_t>(l.id)];
    le << l.id << ',' << l.observations << ',' << l.mean.x() << ',' << l.mean.y() << ','
       << l.mean.z() << ',' << r.mean.x() << ',' << r.mean.y() << ',' << r.mean.z() << ',' << e[q];
    if (e2) le << ',' << (*e2)[q];
    le << '\n';
    ++q;
  }
}

std::vector<std::size_t> slamIslandLeaders(const SlamFilter& f) {
  const SlamState& st = f.state();
  const SlamOptions& o = f.options();
  const auto islands = static_cast<std::size_t>(std::min(o.slam_islands, o.slam_particles));
  std::vector<std::size_t> heaviest(islands, st.poses.size());
  for (std::size_t i = 0; i < st.poses.size(); ++i) {
    std::size_t& h = heaviest[f.islandOf(i)];
    if (h == st.poses.size() || st.logw[i] > st.logw[h]) h = i;
  }
  return heaviest;
}

}  // namespace monoscope
