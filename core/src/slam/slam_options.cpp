// FastSLAM's parameters and modes (slam_options.h).
#include "monoscope/slam_options.h"

#include <cstdio>

#include "monoscope/error.h"

namespace monoscope {

ParamModule SlamOptions::paramModule() {
  return {"slam", "FastSLAM", MONOSCOPE_PARAM_DEFS(MONOSCOPE_SLAM_PARAMS, "slam"),
          [](const ParamSet& p, std::string* why) {
            SlamOptions o = SlamOptions::fromParams(p);
            return o.IsValid(why);
          }};
}

SlamOptions SlamOptions::fromParams(const ParamSet& p_) {
  SlamOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_SLAM_PARAMS)
  return o_;
}

void SlamOptions::toParams(ParamSet* p) const {
  ParamSet& p_ = *p;
  const SlamOptions& o_ = *this;
  MONOSCOPE_WRITE_PARAMS(MONOSCOPE_SLAM_PARAMS)
}

bool SlamOptions::IsValid(std::string* why_) const {
  const SlamOptions& o_ = *this;
  MONOSCOPE_VALIDATE_FIELDS(MONOSCOPE_SLAM_PARAMS)
  if (slam_hyp_min_depth >= slam_hyp_max_depth) {
    if (why_) *why_ = "parameter 'slam_hyp_min_depth' must be below slam_hyp_max_depth";
    return false;
  }
  if (slam_association == "hungarian" && slam_proposal == "fastslam2") {
    if (why_) *why_ = "parameter 'slam_proposal' = fastslam2 needs slam_association = ids";
    return false;
  }
  if (slam_candidates == "particle" && slam_association != "ids") {
    if (why_) *why_ = "parameter 'slam_candidates' = particle needs slam_association = ids";
    return false;
  }
  if (slam_islands > slam_particles) {
    if (why_) *why_ = "parameter 'slam_islands' must not exceed slam_particles";
    return false;
  }
  if (slam_init_min_hyps > slam_hyp_count) {
    if (why_) *why_ = "parameter 'slam_init_min_hyps' must not exceed slam_hyp_count";
    return false;
  }
  // Bounded work (kSlamMaxHypotheses), checked here, before any filter allocates.
  auto tooMany = [&](double n, const char* product, const char* what) {
    if (n <= kSlamMaxHypotheses) return false;
    if (why_) {
      char buf[512];
      std::snprintf(buf, sizeof buf,
                    "parameters %s = %.0f: %s may hold at most %.0f depth hypotheses (about "
                    "%.0f MB); lower them",
                    product, n, what, kSlamMaxHypotheses, kSlamMaxHypotheses * 25.0 / 1e6);
      *why_ = buf;
    }
    return true;
  };
  const double hyps = static_cast<double>(slam_hyp_count);
  if (slam_candidates == "particle" &&
      tooMany(static_cast<double>(slam_particles) * hyps,
              "slam_particles x slam_hyp_count (slam_candidates = particle)",
              "a candidate's histograms over all particles"))
    return false;
  if (tooMany(static_cast<double>(slam_camera_new_max) * hyps,
              "slam_camera_new_max x slam_hyp_count", "the new candidates of one camera frame"))
    return false;
  return true;
}

SlamModes SlamModes::from(const SlamOptions& o) {
  SlamModes m;
  auto bad = [](const char* name, const std::string& v) {
    return Error("parameter '" + std::string(name) + "' has no choice '" + v + "'");
  };
  if (o.slam_candidates == "shared") m.candidates = Candidates::Shared;
  else if (o.slam_candidates == "particle") m.candidates = Candidates::Particle;
  else throw bad("slam_candidates", o.slam_candidates);
  if (o.slam_association == "ids") m.association = Association::Ids;
  else if (o.slam_association == "hungarian") m.association = Association::Hungarian;
  else throw bad("slam_association", o.slam_association);
  if (o.slam_proposal == "fastslam1") m.proposal = Proposal::FastSlam1;
  else if (o.slam_proposal == "fastslam2") m.proposal = Proposal::FastSlam2;
  else throw bad("slam_proposal", o.slam_proposal);
  return m;
}

}  // namespace monoscope
