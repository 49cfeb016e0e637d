// Levenberg-Marquardt (levenberg_marquardt.h).
#include "monoscope/levenberg_marquardt.h"

#include <algorithm>
#include <cmath>

#include "monoscope/error.h"

namespace monoscope {

bool LmOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (max_steps_kept < 1) return fail("max_steps_kept must be >= 1");
  if (max_consecutive_rejections < 1) return fail("max_consecutive_rejections must be >= 1");
  if (!(initial_lambda > 0.0) || !std::isfinite(initial_lambda))
    return fail("initial_lambda must be a finite number > 0");
  if (!(min_lambda > 0.0 && min_lambda <= initial_lambda))
    return fail("min_lambda must be > 0 and <= initial_lambda");
  if (!(max_lambda >= initial_lambda)) return fail("max_lambda must be >= initial_lambda");
  if (!(lambda_decrease >= 1.0) || !std::isfinite(lambda_decrease))
    return fail("lambda_decrease must be a finite number >= 1");
  if (!(lambda_increase > 1.0) || !std::isfinite(lambda_increase))
    return fail("lambda_increase must be a finite number > 1");
  if (!(lambda_increase_on_failure > 1.0) || !std::isfinite(lambda_increase_on_failure))
    return fail("lambda_increase_on_failure must be a finite number > 1");
  if (!(function_tolerance >= 0.0 && function_tolerance <= 1.0))
    return fail("function_tolerance must be in [0, 1]");
  if (!(parameter_tolerance >= 0.0)) return fail("parameter_tolerance must be >= 0");
  return true;
}

const char* toString(LmTermination t) {
  switch (t) {
    case LmTermination::kConverged: return "converged";
    case LmTermination::kMaxIterations: return "max iterations";
    case LmTermination::kNoDecrease: return "no decrease";
    case LmTermination::kAborted: return "aborted";
  }
  return "?";
}

LmSummary solveLevenbergMarquardt(const LmOptions& o, LmProblem& problem,
                                  const LmCallback& callback) {
  std::string why;
  if (!o.IsValid(&why)) throw Error("Levenberg-Marquardt: " + why);
  LmSummary s;
  double cost = problem.Cost();
  s.initial_cost = cost;
  double lambda = o.initial_lambda;
  bool linearized = false;
  int rejections = 0;
  s.termination = LmTermination::kMaxIterations;
  auto report = [&](LmIteration& it) {
    it.iteration = s.iterations;
    it.cost = cost;
    it.steps_kept = s.steps_kept;
    return !callback || callback(it);
  };
  while (s.iterations < o.max_iterations) {
    ++s.iterations;
    if (!linearized) {
      problem.Linearize();
      linearized = true;
    }
    LmIteration it;
    it.lambda = lambda;
    it.solve_failed = !problem.SolveDamped(lambda);
    const double c = it.solve_failed ? std::nan("") : problem.CandidateCost();
    it.candidate_cost = c;
    it.step_kept = !it.solve_failed && std::isfinite(c) && c < cost;
    double rel = 0.0;  // the kept step's relative decrease
    if (it.step_kept) {
      rel = (cost - c) / std::max(cost, 1e-300);
      problem.Accept();
      linearized = false;
      cost = c;
      ++s.steps_kept;
      rejections = 0;
      lambda = std::max(lambda / o.lambda_decrease, o.min_lambda);
    } else {
      lambda *= it.solve_failed ? o.lambda_increase_on_failure : o.lambda_increase;
      ++rejections;
    }
    if (!report(it)) {
      s.termination = LmTermination::kAborted;
      break;
    }
    if (it.step_kept) {
      if (rel < o.function_tolerance || problem.StepNorm() < o.parameter_tolerance) {
        s.termination = LmTermination::kConverged;
        break;
      }
      if (s.steps_kept >= o.max_steps_kept) break;  // kMaxIterations
    } else if (lambda > o.max_lambda || rejections >= o.max_consecutive_rejections) {
      s.termination = LmTermination::kNoDecrease;
      break;
    }
  }
  s.final_cost = cost;
  s.lambda = lambda;
  return s;
}

}  // namespace monoscope
