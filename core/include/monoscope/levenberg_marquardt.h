// Levenberg-Marquardt: the damped Gauss-Newton loop of the odometry correction
// (odometry_correction.h) and of the bundle adjustment of a camera run (slam_refine.h).
// The problem owns its unknowns, its cost and its linear algebra (a dense 2x2 or 5x5 system,
// or a Schur-reduced sparse one); the solver owns the damping schedule, which steps are kept,
// the stopping rules and the progress callback.
//
//   class MyProblem : public LmProblem { ... };     // Cost, Linearize, SolveDamped, ...
//   LmOptions o;                                    // the defaults are slam_refine's schedule
//   o.max_iterations = 30;
//   LmSummary s = solveLevenbergMarquardt(o, problem, [](const LmIteration& it) {
//     std::printf("%d %g\n", it.iteration, it.cost);
//     return true;                                  // false stops the solve ("aborted")
//   });
//
// One iteration tries one step: SolveDamped(lambda) solves the damped normal equations
// (how lambda damps them is the problem's: (1 + lambda) diag(H) or H + lambda diag(H)), and
// the step is kept when the cost falls. A kept step divides lambda by lambda_decrease (not
// below min_lambda), a rejected one multiplies it by lambda_increase, a failed solve by
// lambda_increase_on_failure. The problem is linearized again only after a kept step.
// Deterministic: no randomness, no threads. Reasoning and figures: docs/refine.md.
#pragma once

#include <functional>
#include <limits>
#include <string>

namespace monoscope {

struct LmOptions {
  int max_iterations = 50;          // steps tried (kept or not), >= 1
  int max_steps_kept = std::numeric_limits<int>::max();  // steps kept, >= 1
  // Consecutive rejected steps (failed solves included) before "no decrease", >= 1.
  int max_consecutive_rejections = std::numeric_limits<int>::max();
  double initial_lambda = 1e-4;     // damping at the start, > 0
  double min_lambda = 1e-9;         // least damping after a kept step, > 0, <= initial_lambda
  // "no decrease" when the damping exceeds this after a rejection, >= initial_lambda (may be
  // infinity: no cap).
  double max_lambda = 1e8;
  double lambda_decrease = 3.0;     // lambda /= this after a kept step, >= 1
  double lambda_increase = 4.0;     // lambda *= this after a rejected step, > 1
  double lambda_increase_on_failure = 10.0;  // lambda *= this after a failed solve, > 1
  // "converged" when a kept step lowers the cost by less than this fraction of it, in [0, 1]
  // (0: never).
  double function_tolerance = 1e-6;
  // "converged" when the kept step's LmProblem::StepNorm() is below this, >= 0 (0: never).
  double parameter_tolerance = 0.0;
  bool IsValid(std::string* why) const;
};

enum class LmTermination { kConverged, kMaxIterations, kNoDecrease, kAborted };
// "converged", "max iterations", "no decrease", "aborted".
const char* toString(LmTermination t);

// What the callback sees after each iteration.
struct LmIteration {
  int iteration = 0;            // 1, 2, ...
  double cost = 0.0;            // at the estimate kept after this iteration
  double candidate_cost = 0.0;  // at the step tried (NaN when the solve failed)
  bool step_kept = false;
  bool solve_failed = false;
  double lambda = 0.0;          // the damping this iteration's step was solved with
  int steps_kept = 0;           // so far
};
// Returns false to stop: termination kAborted, the estimate kept so far stays.
using LmCallback = std::function<bool(const LmIteration&)>;

struct LmSummary {
  double initial_cost = 0.0;
  double final_cost = 0.0;      // the cost of the estimate the problem holds at the end
  int iterations = 0;           // steps tried
  int steps_kept = 0;
  double lambda = 0.0;          // damping at the end
  LmTermination termination = LmTermination::kMaxIterations;
};

// The problem the solver drives. Calls: Cost() once at the start; per iteration Linearize()
// when the estimate changed since the last linearization (always before the first
// SolveDamped), SolveDamped(lambda), CandidateCost() when it succeeded, Accept() when that
// cost is finite and lower than the current one.
class LmProblem {
 public:
  virtual ~LmProblem() = default;
  virtual double Cost() = 0;                    // at the current estimate
  virtual void Linearize() = 0;                 // the normal equations there
  virtual bool SolveDamped(double lambda) = 0;  // the candidate step; false: it failed
  virtual double CandidateCost() = 0;           // at the candidate
  virtual void Accept() = 0;                    // the candidate becomes the estimate
  // A size of the last kept step for parameter_tolerance (e.g. its largest component).
  virtual double StepNorm() const { return std::numeric_limits<double>::infinity(); }
};

// Throws Error when the options are invalid (the field and its rule).
LmSummary solveLevenbergMarquardt(const LmOptions& o, LmProblem& problem,
                                  const LmCallback& callback = {});

}  // namespace monoscope
