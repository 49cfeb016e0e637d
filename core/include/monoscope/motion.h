// Monoscope: odometry motion models. Forward-sideward-rotate (FSR, from "Localization and
// mapping using a single-perspective camera", IJRST 2012) and, for comparison, Thrun's
// rotate-forward-rotate (RFR), behind one interface; every draw comes from the caller's Rng.
//
//   std::unique_ptr<MotionModel> m = makeMotionModel(MotionOptions::fromParams(p));
//   m->propagate(odomPrev, odomCur, particles.data(), particles.size(), rng);
//
// The alphas scale a standard deviation, not a variance (alpha_for in m/m, alpha_rot in
// rad/rad, alpha_rot_for in rad/m, ...). The equations, the wrapping of the rotation and why
// FSR is kept over RFR are in docs/motion.md.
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
         "Odometry motion model: fsr = forward-sideward-rotate (the paper's), rfr = "          \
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
