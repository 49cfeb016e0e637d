// Monoscope: odometry motion models.
//
// Two models behind one interface, both drawing from an Rng seeded from the parameters:
//
// * ForwardSidewardRotate (FSR), the seed's Table 1. The odometry step from x̄(t-1) to x̄(t)
//   is expressed in the frame of x̄(t-1) as
//     for  = -(x̄t - x̄t-1)·sin β̄t-1 + (ȳt - ȳt-1)·cos β̄t-1
//     side =  (x̄t - x̄t-1)·cos β̄t-1 + (ȳt - ȳt-1)·sin β̄t-1
//     rot  =  β̄t - β̄t-1, wrapped to (-π, π]
//   The seed writes "mod 2π" for rot; wrapping into [0, 2π) would turn a tiny clockwise turn
//   into a rotation of nearly 2π and the noise term α_rot·rot would explode. We wrap to
//   (-π, π]. Noise is added per component,
//     for_n  = for  + sample(α_for·|for|)
//     side_n = side + sample(α_side·|side|)
//     rot_n  = rot  + sample(α_rot·|rot|) + sample(α_rot_for·|for|)
//   and applied in the particle's frame:
//     x' = x - for_n·sin β + side_n·cos β;  y' = y + for_n·cos β + side_n·sin β;
//     β' = (β + rot_n) wrapped to [0, 2π).
//
// * RotateForwardRotate (RFR), Thrun, Burgard and Fox, Probabilistic Robotics, Table 5.6:
//   rot1 = direction of travel - β̄t-1, trans = |Δ|, rot2 = rot - rot1, with
//     σ_rot1 = sqrt((α1·rot1)² + (α2·trans)²), σ_trans = sqrt((α3·trans)² + (α4·(|rot1|+|rot2|))²),
//     σ_rot2 = sqrt((α1·rot2)² + (α2·trans)²).
//   A tiny backward step (−1 mm, no rotation) gives rot1 = π, rot2 = −π: RFR adds the noise
//   of a half-turn to the heading, where FSR stays within a tiny spread. That is the problem
//   the seed's FSR model solves.
//
// THE MEANING OF EVERY ALPHA: sample(σ) draws from N(0, σ²) — the alphas scale a STANDARD
// DEVIATION, not a variance (the seed's "variance σ" is read as σ being the spread). Hence
// alpha_for is in metres of standard deviation per metre travelled (m/m), alpha_rot in rad/rad,
// alpha_rot_for in rad/m, and so on. The same meaning holds in the panel, files and CLI.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "monoscope/geometry.h"
#include "monoscope/params.h"
#include "monoscope/rng.h"

// The motion module's parameters: the single definition (see params.h).
#define MONOSCOPE_MOTION_PARAMS(REAL, INT, BOOL, CHOICE)                                      \
  CHOICE(motion_model, "fsr", "fsr|rfr",                                                       \
         "Odometry motion model: fsr = forward-sideward-rotate (the seed's), rfr = "           \
         "rotate-forward-rotate (Thrun's), for comparison")                                     \
  REAL(alpha_for, 0.05, 0.0, 5.0, "m/m",                                                       \
       "FSR: standard deviation of the forward translation per metre of forward odometry")     \
  REAL(alpha_side, 0.05, 0.0, 5.0, "m/m",                                                      \
       "FSR: standard deviation of the sideward translation per metre of sideward odometry")   \
  REAL(alpha_rot, 0.05, 0.0, 5.0, "rad/rad",                                                   \
       "FSR: standard deviation of the rotation per radian of odometry rotation")              \
  REAL(alpha_rot_for, 0.02, 0.0, 5.0, "rad/m",                                                 \
       "FSR: standard deviation of the rotation per metre of forward odometry")                \
  REAL(rfr_alpha1, 0.05, 0.0, 5.0, "rad/rad",                                                  \
       "RFR: standard deviation of each rotation per radian of that rotation")                 \
  REAL(rfr_alpha2, 0.02, 0.0, 5.0, "rad/m",                                                    \
       "RFR: standard deviation of each rotation per metre of translation")                    \
  REAL(rfr_alpha3, 0.05, 0.0, 5.0, "m/m",                                                      \
       "RFR: standard deviation of the translation per metre of translation")                  \
  REAL(rfr_alpha4, 0.01, 0.0, 5.0, "m/rad",                                                    \
       "RFR: standard deviation of the translation per radian of rotation")

namespace monoscope {

struct MotionOptions {
  MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_MOTION_PARAMS)

  static ParamModule paramModule();
  static MotionOptions fromParams(const ParamSet& p);
  void toParams(ParamSet* p) const;
  bool IsValid(std::string* why) const;
};

// The odometry step in FSR's terms, in the frame of the previous odometry pose.
struct FsrStep {
  double forward_m = 0.0;
  double side_m = 0.0;
  double rot_rad = 0.0;  // (-π, π]
};
FsrStep decomposeFsr(const Pose2& odomPrev, const Pose2& odomCur);

// The odometry step in RFR's terms.
struct RfrStep {
  double rot1_rad = 0.0;  // (-π, π]; 0 when trans is 0
  double trans_m = 0.0;   // >= 0
  double rot2_rad = 0.0;  // (-π, π]
};
RfrStep decomposeRfr(const Pose2& odomPrev, const Pose2& odomCur);

class MotionModel {
 public:
  virtual ~MotionModel() = default;
  virtual std::string name() const = 0;

  // Moves every pose in poses[0..n) by the odometry step odomPrev → odomCur, each with its own
  // sampled noise, in order: the draws for poses[i] come before those of poses[i+1].
  virtual void propagate(const Pose2& odomPrev, const Pose2& odomCur, Pose2* poses,
                         std::size_t n, Rng& rng) const = 0;
  // The noise-free motion.
  virtual Pose2 apply(const Pose2& pose, const Pose2& odomPrev, const Pose2& odomCur) const = 0;

  Pose2 sample(const Pose2& pose, const Pose2& odomPrev, const Pose2& odomCur, Rng& rng) const {
    Pose2 p = pose;
    propagate(odomPrev, odomCur, &p, 1, rng);
    return p;
  }
};

class ForwardSidewardRotate final : public MotionModel {
 public:
  explicit ForwardSidewardRotate(const MotionOptions& o);
  std::string name() const override { return "fsr"; }
  void propagate(const Pose2& odomPrev, const Pose2& odomCur, Pose2* poses, std::size_t n,
                 Rng& rng) const override;
  Pose2 apply(const Pose2& pose, const Pose2& odomPrev, const Pose2& odomCur) const override;

 private:
  double aFor_, aSide_, aRot_, aRotFor_;
};

class RotateForwardRotate final : public MotionModel {
 public:
  explicit RotateForwardRotate(const MotionOptions& o);
  std::string name() const override { return "rfr"; }
  void propagate(const Pose2& odomPrev, const Pose2& odomCur, Pose2* poses, std::size_t n,
                 Rng& rng) const override;
  Pose2 apply(const Pose2& pose, const Pose2& odomPrev, const Pose2& odomCur) const override;

 private:
  double a1_, a2_, a3_, a4_;
};

// The model named by o.motion_model. Throws Error if the options are invalid.
std::unique_ptr<MotionModel> makeMotionModel(const MotionOptions& o);

}  // namespace monoscope
