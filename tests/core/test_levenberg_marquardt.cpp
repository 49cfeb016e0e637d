// The shared Levenberg-Marquardt loop (levenberg_marquardt.h): a small least-squares problem
// solved to its minimum, the damping schedule, the stopping rules, the callback's abort, and
// the options' rules.
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/levenberg_marquardt.h"

using namespace monoscope;

namespace {

// Rosenbrock as least squares: r = (10 (y - x^2), 1 - x), minimum 0 at (1, 1).
class Rosenbrock final : public LmProblem {
 public:
  Eigen::Vector2d x{-1.2, 1.0};
  int linearizations = 0;
  double Cost() override { return cost(x); }
  void Linearize() override {
    ++linearizations;
    J_ << -20.0 * x(0), 10.0, -1.0, 0.0;
    r_ = res(x);
  }
  bool SolveDamped(double lambda) override {
    Eigen::Matrix2d H = J_.transpose() * J_;
    H.diagonal() *= 1.0 + lambda;
    cand_ = x - H.ldlt().solve(J_.transpose() * r_);
    return true;
  }
  double CandidateCost() override { return cost(cand_); }
  void Accept() override {
    step_ = cand_ - x;
    x = cand_;
  }
  double StepNorm() const override { return step_.cwiseAbs().maxCoeff(); }

 private:
  static Eigen::Vector2d res(const Eigen::Vector2d& v) {
    return {10.0 * (v(1) - v(0) * v(0)), 1.0 - v(0)};
  }
  static double cost(const Eigen::Vector2d& v) { return 0.5 * res(v).squaredNorm(); }
  Eigen::Matrix2d J_;
  Eigen::Vector2d r_, cand_, step_{1.0, 1.0};
};

// A problem whose steps never lower the cost (and whose solve fails every other time).
class Stuck final : public LmProblem {
 public:
  int solves = 0;
  double Cost() override { return 1.0; }
  void Linearize() override {}
  bool SolveDamped(double) override { return ++solves % 2 == 0; }
  double CandidateCost() override { return 2.0; }
  void Accept() override { ADD_FAILURE() << "no step lowers the cost"; }
};

}  // namespace

TEST(LevenbergMarquardt, SolvesRosenbrockToItsMinimum) {
  Rosenbrock p;
  LmOptions o;
  o.max_iterations = 200;
  o.function_tolerance = 0.0;
  o.parameter_tolerance = 1e-10;
  std::vector<double> costs;
  const LmSummary s = solveLevenbergMarquardt(o, p, [&](const LmIteration& it) {
    costs.push_back(it.cost);
    return true;
  });
  EXPECT_EQ(s.termination, LmTermination::kConverged);
  EXPECT_NEAR(p.x(0), 1.0, 1e-8);
  EXPECT_NEAR(p.x(1), 1.0, 1e-8);
  EXPECT_LT(s.final_cost, 1e-16);
  EXPECT_DOUBLE_EQ(s.initial_cost, 12.1);
  ASSERT_EQ(static_cast<int>(costs.size()), s.iterations);
  for (std::size_t i = 1; i < costs.size(); ++i) EXPECT_LE(costs[i], costs[i - 1]);
  // Linearized once at the start and once after each kept step but the last.
  EXPECT_EQ(p.linearizations, s.steps_kept);
}

TEST(LevenbergMarquardt, CallbackAbortsAndKeepsTheEstimate) {
  Rosenbrock p;
  LmOptions o;
  int calls = 0;
  const LmSummary s = solveLevenbergMarquardt(o, p, [&](const LmIteration& it) {
    ++calls;
    return it.iteration < 3;
  });
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(s.iterations, 3);
  EXPECT_EQ(s.termination, LmTermination::kAborted);
  EXPECT_STREQ(toString(s.termination), "aborted");
  EXPECT_DOUBLE_EQ(s.final_cost, p.Cost());
}

TEST(LevenbergMarquardt, DampingGrowsUntilTheCapOrTheRejectionLimit) {
  Stuck p;
  LmOptions o;  // 1e-4, x4 on a rejection, x10 on a failed solve, cap 1e8
  o.max_iterations = 1000;
  std::vector<double> lambdas;
  const LmSummary s = solveLevenbergMarquardt(o, p, [&](const LmIteration& it) {
    EXPECT_FALSE(it.step_kept);
    EXPECT_EQ(it.solve_failed, std::isnan(it.candidate_cost));
    lambdas.push_back(it.lambda);
    return true;
  });
  EXPECT_EQ(s.termination, LmTermination::kNoDecrease);
  EXPECT_GT(s.lambda, o.max_lambda);
  ASSERT_GE(lambdas.size(), 3u);
  EXPECT_DOUBLE_EQ(lambdas[1], 1e-3);   // failed solve: x10
  EXPECT_DOUBLE_EQ(lambdas[2], 4e-3);   // rejected step: x4
  EXPECT_DOUBLE_EQ(s.final_cost, 1.0);

  Stuck q;
  o.max_consecutive_rejections = 5;
  const LmSummary t = solveLevenbergMarquardt(o, q);
  EXPECT_EQ(t.termination, LmTermination::kNoDecrease);
  EXPECT_EQ(t.iterations, 5);
}

TEST(LevenbergMarquardt, StopsAtTheIterationAndKeptStepLimits) {
  Rosenbrock p;
  LmOptions o;
  o.function_tolerance = 0.0;
  o.max_iterations = 4;
  EXPECT_EQ(solveLevenbergMarquardt(o, p).termination, LmTermination::kMaxIterations);
  Rosenbrock q;
  o.max_iterations = 100;
  o.max_steps_kept = 2;
  const LmSummary s = solveLevenbergMarquardt(o, q);
  EXPECT_EQ(s.termination, LmTermination::kMaxIterations);
  EXPECT_EQ(s.steps_kept, 2);
}

TEST(LevenbergMarquardt, InvalidOptionsNameTheField) {
  Rosenbrock p;
  auto bad = [&](auto edit, const std::string& field) {
    LmOptions o;
    edit(o);
    std::string why;
    EXPECT_FALSE(o.IsValid(&why));
    EXPECT_NE(why.find(field), std::string::npos) << why;
    EXPECT_THROW(solveLevenbergMarquardt(o, p), Error);
  };
  bad([](LmOptions& o) { o.max_iterations = 0; }, "max_iterations");
  bad([](LmOptions& o) { o.initial_lambda = -1.0; }, "initial_lambda");
  bad([](LmOptions& o) { o.min_lambda = 1.0; }, "min_lambda");
  bad([](LmOptions& o) { o.lambda_decrease = 0.5; }, "lambda_decrease");
  bad([](LmOptions& o) { o.lambda_increase = 1.0; }, "lambda_increase");
  bad([](LmOptions& o) { o.function_tolerance = 2.0; }, "function_tolerance");
  bad([](LmOptions& o) { o.max_lambda = 1e-9; }, "max_lambda");
  std::string why;
  EXPECT_TRUE(LmOptions().IsValid(&why));
}
