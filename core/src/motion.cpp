#include "monoscope/motion.h"

#include <cmath>

#include "monoscope/error.h"

namespace monoscope {

ParamModule MotionOptions::paramModule() {
  return {"motion", "Motion model", MONOSCOPE_PARAM_DEFS(MONOSCOPE_MOTION_PARAMS, "motion"), {}};
}

MotionOptions MotionOptions::fromParams(const ParamSet& p_) {
  MotionOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_MOTION_PARAMS)
  return o_;
}

void MotionOptions::toParams(ParamSet* p) const {
  ParamSet& p_ = *p;
  const MotionOptions& o_ = *this;
  MONOSCOPE_WRITE_PARAMS(MONOSCOPE_MOTION_PARAMS)
}

bool MotionOptions::IsValid(std::string* why_) const {
  const MotionOptions& o_ = *this;
  MONOSCOPE_VALIDATE_FIELDS(MONOSCOPE_MOTION_PARAMS)
  return true;
}

FsrStep decomposeFsr(const Pose2& a, const Pose2& b) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double s = std::sin(a.beta), c = std::cos(a.beta);
  FsrStep st;
  st.forward_m = -dx * s + dy * c;
  st.side_m = dx * c + dy * s;
  st.rot_rad = wrapPi(b.beta - a.beta);  // (-π, π], not the paper's [0, 2π): see motion.h
  return st;
}

RfrStep decomposeRfr(const Pose2& a, const Pose2& b) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  RfrStep st;
  st.trans_m = std::hypot(dx, dy);
  const double rot = wrapPi(b.beta - a.beta);
  if (st.trans_m > 0.0) {
    // Direction of travel in the beta convention (0 = +y, counter-clockwise).
    const double travel = std::atan2(-dx, dy);
    st.rot1_rad = wrapPi(travel - a.beta);
  }
  st.rot2_rad = wrapPi(rot - st.rot1_rad);
  return st;
}

// ---------------------------------------------------------------- FSR

ForwardSidewardRotate::ForwardSidewardRotate(const MotionOptions& o)
    : aFor_(o.alpha_for), aSide_(o.alpha_side), aRot_(o.alpha_rot), aRotFor_(o.alpha_rot_for) {}

void ForwardSidewardRotate::propagate(const Pose2& odomPrev, const Pose2& odomCur, Pose2* poses,
                                      std::size_t n, Rng& rng) const {
  const FsrStep st = decomposeFsr(odomPrev, odomCur);
  const double sFor = aFor_ * std::fabs(st.forward_m);
  const double sSide = aSide_ * std::fabs(st.side_m);
  const double sRot = aRot_ * std::fabs(st.rot_rad);
  const double sRotFor = aRotFor_ * std::fabs(st.forward_m);
  for (std::size_t i = 0; i < n; ++i) {
    const double f = st.forward_m + rng.gaussian(sFor);
    const double sd = st.side_m + rng.gaussian(sSide);
    double r = st.rot_rad + rng.gaussian(sRot);
    r += rng.gaussian(sRotFor);
    poses[i] = poses[i].compose(sd, f, r);
  }
}

Pose2 ForwardSidewardRotate::apply(const Pose2& pose, const Pose2& odomPrev,
                                   const Pose2& odomCur) const {
  const FsrStep st = decomposeFsr(odomPrev, odomCur);
  return pose.compose(st.side_m, st.forward_m, st.rot_rad);
}

// ---------------------------------------------------------------- RFR

RotateForwardRotate::RotateForwardRotate(const MotionOptions& o)
    : a1_(o.rfr_alpha1), a2_(o.rfr_alpha2), a3_(o.rfr_alpha3), a4_(o.rfr_alpha4) {}

namespace {
Pose2 applyRfr(const Pose2& p, double rot1, double trans, double rot2) {
  const double h = p.beta + rot1;
  return {p.x - trans * std::sin(h), p.y + trans * std::cos(h), wrapTwoPi(h + rot2)};
}
}  // namespace

void RotateForwardRotate::propagate(const Pose2& odomPrev, const Pose2& odomCur, Pose2* poses,
                                    std::size_t n, Rng& rng) const {
  const RfrStep st = decomposeRfr(odomPrev, odomCur);
  const double sRot1 = std::hypot(a1_ * st.rot1_rad, a2_ * st.trans_m);
  const double sTrans =
      std::hypot(a3_ * st.trans_m, a4_ * (std::fabs(st.rot1_rad) + std::fabs(st.rot2_rad)));
  const double sRot2 = std::hypot(a1_ * st.rot2_rad, a2_ * st.trans_m);
  for (std::size_t i = 0; i < n; ++i) {
    const double r1 = st.rot1_rad + rng.gaussian(sRot1);
    const double t = st.trans_m + rng.gaussian(sTrans);
    const double r2 = st.rot2_rad + rng.gaussian(sRot2);
    poses[i] = applyRfr(poses[i], r1, t, r2);
  }
}

Pose2 RotateForwardRotate::apply(const Pose2& pose, const Pose2& odomPrev,
                                 const Pose2& odomCur) const {
  const RfrStep st = decomposeRfr(odomPrev, odomCur);
  return applyRfr(pose, st.rot1_rad, st.trans_m, st.rot2_rad);
}

std::unique_ptr<MotionModel> makeMotionModel(const MotionOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  if (o.motion_model == "rfr") return std::make_unique<RotateForwardRotate>(o);
  return std::make_unique<ForwardSidewardRotate>(o);
}

}  // namespace monoscope
