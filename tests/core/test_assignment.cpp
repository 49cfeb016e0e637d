// The assignment solver: optimality against brute force (n, m <= 8, with unmatched costs and
// forbidden pairs) and against scipy.optimize.linear_sum_assignment (up to 500 x 700, ties,
// forbidden entries and rows, empty and 1 x 1), components, determinism and errors.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/assignment.h"
#include "monoscope/error.h"
#include "monoscope/rng.h"
#include "test_support.h"

using namespace monoscope;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Objective of a (possibly partial) assignment: (unmatched with +inf cost, finite total).
struct Objective {
  int mustMatchUnmatched = 0;
  double cost = 0.0;
};

// Checks that r is a consistent assignment that never uses a forbidden pair, and returns its
// objective recomputed from scratch.
Objective checkAndScore(const CostMatrix& c, const std::vector<double>& rowU,
                        const std::vector<double>& colU, const AssignmentResult& r) {
  const int n = static_cast<int>(c.rows()), m = static_cast<int>(c.cols());
  EXPECT_EQ(r.row_to_col.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(r.col_to_row.size(), static_cast<std::size_t>(m));
  Objective o;
  int matched = 0;
  for (int i = 0; i < n; ++i) {
    const int j = r.row_to_col[static_cast<std::size_t>(i)];
    if (j < 0) {
      if (std::isfinite(rowU[static_cast<std::size_t>(i)])) o.cost += rowU[static_cast<std::size_t>(i)];
      else ++o.mustMatchUnmatched;
      continue;
    }
    EXPECT_LT(j, m);
    EXPECT_EQ(r.col_to_row[static_cast<std::size_t>(j)], i);
    EXPECT_TRUE(std::isfinite(c(i, j))) << "forbidden pair (" << i << ", " << j << ") chosen";
    o.cost += c(i, j);
    ++matched;
  }
  for (int j = 0; j < m; ++j) {
    const int i = r.col_to_row[static_cast<std::size_t>(j)];
    if (i >= 0) {
      EXPECT_EQ(r.row_to_col[static_cast<std::size_t>(i)], j);
      continue;
    }
    if (std::isfinite(colU[static_cast<std::size_t>(j)])) o.cost += colU[static_cast<std::size_t>(j)];
    else ++o.mustMatchUnmatched;
  }
  EXPECT_EQ(matched, r.matched);
  EXPECT_EQ(o.mustMatchUnmatched, r.unmatched_must_match);
  EXPECT_NEAR(o.cost, r.total_cost, 1e-9 * (1.0 + std::fabs(o.cost)));
  return o;
}

// Best objective over every partial injective map rows -> columns, lexicographically.
struct BruteForce {
  const CostMatrix& c;
  const std::vector<double>& rowU;
  const std::vector<double>& colU;
  std::vector<char> used;
  Objective best{std::numeric_limits<int>::max(), kInf};

  void run() {
    used.assign(static_cast<std::size_t>(c.cols()), 0);
    rec(0, 0, 0.0);
  }
  void rec(int i, int k, double x) {
    const int n = static_cast<int>(c.rows()), m = static_cast<int>(c.cols());
    if (i == n) {
      for (int j = 0; j < m; ++j) {
        if (used[static_cast<std::size_t>(j)]) continue;
        if (std::isfinite(colU[static_cast<std::size_t>(j)])) x += colU[static_cast<std::size_t>(j)];
        else ++k;
      }
      if (k < best.mustMatchUnmatched || (k == best.mustMatchUnmatched && x < best.cost))
        best = {k, x};
      return;
    }
    const double u = rowU[static_cast<std::size_t>(i)];
    if (std::isfinite(u)) rec(i + 1, k, x + u);
    else rec(i + 1, k + 1, x);
    for (int j = 0; j < m; ++j) {
      if (used[static_cast<std::size_t>(j)] || !std::isfinite(c(i, j))) continue;
      used[static_cast<std::size_t>(j)] = 1;
      rec(i + 1, k, x + c(i, j));
      used[static_cast<std::size_t>(j)] = 0;
    }
  }
};

CostMatrix randomMatrix(Rng& rng, int n, int m, double pInf, bool integers) {
  CostMatrix c(n, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double v = integers ? static_cast<double>(rng.below(4)) : rng.uniform(-1.0, 3.0);
      c(i, j) = rng.uniform() < pInf ? kInf : v;
    }
  return c;
}

}  // namespace

TEST(Assignment, MatchesBruteForceOnSmallMatricesWithUnmatchedCostsAndForbiddenPairs) {
  Rng rng(20261214);
  int cases = 0;
  for (int t = 0; t < 700; ++t) {
    const int n = static_cast<int>(rng.below(8)) + 1;
    const int m = t < 40 ? 8 : static_cast<int>(rng.below(8)) + 1;
    const int nn = t < 40 ? 8 : n;
    const double pInf = (t % 4 == 0) ? 0.0 : rng.uniform(0.0, 0.7);
    const CostMatrix c = randomMatrix(rng, nn, m, pInf, t % 3 == 0);
    AssignmentOptions o;
    // Unmatched costs: none (+inf), a scalar, per element, or per element with some +inf.
    const int mode = t % 5;
    if (mode == 1) {
      o.row_unmatched_cost = rng.uniform(0.0, 2.0);
      o.col_unmatched_cost = rng.uniform(0.0, 2.0);
    } else if (mode >= 2) {
      for (int i = 0; i < nn; ++i)
        o.row_unmatched_costs.push_back(mode == 4 && rng.uniform() < 0.3 ? kInf : rng.uniform(0.0, 2.0));
      for (int j = 0; j < m; ++j)
        o.col_unmatched_costs.push_back(mode >= 3 && rng.uniform() < 0.3 ? kInf : rng.uniform(0.0, 2.0));
    }
    const std::vector<double> rowU = o.row_unmatched_costs.empty()
        ? std::vector<double>(static_cast<std::size_t>(nn), o.row_unmatched_cost) : o.row_unmatched_costs;
    const std::vector<double> colU = o.col_unmatched_costs.empty()
        ? std::vector<double>(static_cast<std::size_t>(m), o.col_unmatched_cost) : o.col_unmatched_costs;
    BruteForce bf{c, rowU, colU, {}};
    bf.run();
    for (bool split : {true, false}) {
      o.split_components = split;
      const AssignmentResult r = solveAssignment(c, o);
      const Objective got = checkAndScore(c, rowU, colU, r);
      ASSERT_EQ(got.mustMatchUnmatched, bf.best.mustMatchUnmatched)
          << "case " << t << " (" << nn << " x " << m << ", mode " << mode << ", split " << split << ")";
      ASSERT_NEAR(got.cost, bf.best.cost, 1e-9) << "case " << t << " (" << nn << " x " << m
                                                << ", mode " << mode << ", split " << split << ")";
    }
    ++cases;
  }
  EXPECT_EQ(cases, 700);
}

TEST(Assignment, AgreesWithScipyLinearSumAssignment) {
  const std::string py = "/usr/bin/python3";
  const std::string script = test::sourceDir() + "/tests/core/lsa_reference.py";
  if (test::runCommand(py + " -c 'import scipy.optimize'").exitCode != 0)
    GTEST_SKIP() << "/usr/bin/python3 with scipy is not available (Debian's python3-scipy)";

  struct Case {
    int n, m;
    double pInf;
    bool integers;
    int forbiddenRows;  // rows made entirely forbidden
    int forbiddenCols;
  };
  const std::vector<Case> cases = {
      {0, 5, 0, false, 0, 0},      {5, 0, 0, false, 0, 0},     {0, 0, 0, false, 0, 0},
      {1, 1, 0, false, 0, 0},      {1, 1, 0, true, 0, 0},      {1, 7, 0, false, 0, 0},
      {7, 1, 0, false, 0, 0},      {50, 50, 0, true, 0, 0},    {60, 90, 0, true, 0, 0},
      {90, 60, 0.3, true, 0, 0},   {100, 100, 0, false, 0, 0}, {100, 100, 0.5, false, 3, 2},
      {200, 150, 0.8, false, 5, 5}, {120, 120, 0.97, false, 0, 0}, {300, 300, 0, true, 0, 0},
      {300, 400, 0.2, false, 10, 0}, {500, 700, 0, false, 0, 0}, {500, 700, 0.3, true, 7, 0},
      {700, 500, 0.1, false, 0, 9},
  };
  Rng rng(7);
  std::vector<CostMatrix> mats;
  const std::string dir = test::tempDir("lsa");
  {
    std::ofstream f(dir + "/in.txt");
    f.precision(17);
    for (const Case& cs : cases) {
      CostMatrix c = randomMatrix(rng, cs.n, cs.m, cs.pInf, cs.integers);
      for (int k = 0; k < cs.forbiddenRows; ++k) c.row(static_cast<int>(rng.below(static_cast<std::uint64_t>(cs.n)))).setConstant(kInf);
      for (int k = 0; k < cs.forbiddenCols; ++k) c.col(static_cast<int>(rng.below(static_cast<std::uint64_t>(cs.m)))).setConstant(kInf);
      f << cs.n << " " << cs.m << "\n";
      for (int i = 0; i < cs.n; ++i) {
        for (int j = 0; j < cs.m; ++j) {
          if (std::isinf(c(i, j))) f << "inf ";
          else f << c(i, j) << " ";
        }
        f << "\n";
      }
      mats.push_back(c);
    }
  }
  const auto res = test::runCommand(py + " " + script + " " + dir + "/in.txt " + dir + "/out.txt");
  ASSERT_EQ(res.exitCode, 0) << res.err;
  std::istringstream ref(test::readFile(dir + "/out.txt"));
  for (std::size_t k = 0; k < cases.size(); ++k) {
    int refMatched = -1;
    double refCost = 0.0;
    ASSERT_TRUE(static_cast<bool>(ref >> refMatched >> refCost)) << "no scipy result for case " << k;
    const CostMatrix& c = mats[k];
    const std::vector<double> rowU(static_cast<std::size_t>(c.rows()), kInf);
    const std::vector<double> colU(static_cast<std::size_t>(c.cols()), kInf);
    const AssignmentResult r = solveAssignment(c);
    const Objective got = checkAndScore(c, rowU, colU, r);
    EXPECT_EQ(r.matched, refMatched) << "case " << k << " (" << c.rows() << " x " << c.cols() << ")";
    EXPECT_NEAR(r.matched_cost, refCost, 1e-9 * (1.0 + std::fabs(refCost)))
        << "case " << k << " (" << c.rows() << " x " << c.cols() << ")";
    EXPECT_EQ(got.mustMatchUnmatched,
              static_cast<int>(c.rows() + c.cols()) - 2 * refMatched);
  }
}

TEST(Assignment, NaNAndMinusInfGiveClearErrors) {
  CostMatrix c = CostMatrix::Constant(4, 5, 1.0);
  c(2, 3) = std::numeric_limits<double>::quiet_NaN();
  try {
    solveAssignment(c);
    FAIL() << "NaN accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("(row 2, column 3) is NaN"), std::string::npos) << e.what();
  }
  c(2, 3) = -kInf;
  EXPECT_THROW(solveAssignment(c), Error);
  c(2, 3) = 1.0;
  AssignmentOptions o;
  o.row_unmatched_cost = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(solveAssignment(c, o), Error);
  AssignmentOptions o2;
  o2.col_unmatched_costs = {1.0, 2.0};  // 5 columns
  EXPECT_THROW(solveAssignment(c, o2), Error);
}

TEST(Assignment, UnmatchedCostDecidesBetweenMatchingAndLeaving) {
  // A pair is matched only when it costs less than leaving its row and column unmatched.
  CostMatrix c(2, 2);
  c << 0.5, kInf, kInf, 1.5;
  AssignmentOptions o;
  o.row_unmatched_cost = 0.5;
  o.col_unmatched_cost = 0.5;
  const AssignmentResult r = solveAssignment(c, o);
  EXPECT_EQ(r.row_to_col[0], 0);
  EXPECT_EQ(r.row_to_col[1], -1);  // 1.5 > 0.5 + 0.5
  EXPECT_EQ(r.col_to_row[1], -1);
  EXPECT_DOUBLE_EQ(r.total_cost, 0.5 + 1.0);
  // Exactly at the threshold the solver leaves them unmatched (documented tie rule).
  c(1, 1) = 1.0;
  EXPECT_EQ(solveAssignment(c, o).row_to_col[1], -1);
  // The global optimum is not greedy: row 0 gives up its cheapest column for row 1.
  CostMatrix g(2, 2);
  g << 0.1, 0.2, 0.15, 5.0;
  const AssignmentResult rg = solveAssignment(g);
  EXPECT_EQ(rg.row_to_col[0], 1);
  EXPECT_EQ(rg.row_to_col[1], 0);
  EXPECT_DOUBLE_EQ(rg.total_cost, 0.35);
}

TEST(Assignment, InfeasibleWithoutUnmatchedCostsGivesMaximumCardinalityOfMinimumCost) {
  // Two rows compete for one allowed column: the cheaper one wins, whatever the row order.
  CostMatrix c(2, 2);
  c << 10.0, kInf, 1.0, kInf;
  const AssignmentResult r = solveAssignment(c);
  EXPECT_EQ(r.matched, 1);
  EXPECT_EQ(r.row_to_col[1], 0);
  EXPECT_EQ(r.row_to_col[0], -1);
  EXPECT_DOUBLE_EQ(r.matched_cost, 1.0);
  EXPECT_EQ(r.unmatched_must_match, 2);  // row 0 and column 1
}

TEST(Assignment, GatedProblemSplitsIntoComponents) {
  // Three blocks on the diagonal, one isolated row and one isolated column.
  Rng rng(3);
  CostMatrix c = CostMatrix::Constant(10, 10, kInf);
  const int blocks[3][2] = {{0, 3}, {3, 6}, {6, 9}};
  for (const auto& b : blocks)
    for (int i = b[0]; i < b[1]; ++i)
      for (int j = b[0]; j < b[1]; ++j) c(i, j) = rng.uniform();
  const AssignmentResult r = solveAssignment(c);
  EXPECT_EQ(r.components, 3);
  EXPECT_EQ(r.largest_component, 6);
  EXPECT_EQ(r.matched, 9);
  EXPECT_EQ(r.row_to_col[9], -1);
  EXPECT_EQ(r.col_to_row[9], -1);
  AssignmentOptions whole;
  whole.split_components = false;
  const AssignmentResult w = solveAssignment(c, whole);
  EXPECT_EQ(w.components, 1);
  EXPECT_NEAR(w.matched_cost, r.matched_cost, 1e-12);
}

TEST(Assignment, DeterministicTieBreaking) {
  // Every assignment of an all-equal matrix is optimal; the solver always returns the same.
  const CostMatrix c = CostMatrix::Constant(6, 9, 2.0);
  const AssignmentResult a = solveAssignment(c);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(solveAssignment(c).row_to_col, a.row_to_col);
  EXPECT_EQ(a.matched, 6);
  EXPECT_DOUBLE_EQ(a.total_cost, 12.0);
  Rng rng(11);
  const CostMatrix t = randomMatrix(rng, 80, 80, 0.2, true);  // many ties
  const AssignmentResult b = solveAssignment(t);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(solveAssignment(t).row_to_col, b.row_to_col);
}

TEST(Assignment, EmptyAndTrivialMatrices) {
  const AssignmentResult e = solveAssignment(CostMatrix(0, 4));
  EXPECT_EQ(e.matched, 0);
  EXPECT_EQ(e.col_to_row, std::vector<int>(4, -1));
  AssignmentOptions o;
  o.col_unmatched_cost = 0.25;
  EXPECT_DOUBLE_EQ(solveAssignment(CostMatrix(0, 4), o).total_cost, 1.0);
  CostMatrix one(1, 1);
  one << -3.5;
  const AssignmentResult r1 = solveAssignment(one);
  EXPECT_EQ(r1.row_to_col[0], 0);
  EXPECT_DOUBLE_EQ(r1.total_cost, -3.5);
  one(0, 0) = kInf;
  EXPECT_EQ(solveAssignment(one).matched, 0);
}

TEST(AssignmentCli, PrintsTotalThenPairsAndNamesFileAndLineOnErrors) {
  const std::string dir = test::tempDir("assign_cli");
  {
    std::ofstream f(dir + "/c.txt");
    f << "# a 3 x 4 cost matrix\n4 1 3 inf\n2 0 5 3\n\n3 2 2 inf\n";
  }
  const auto r = test::runCommand(test::cliPath() + " assign " + dir + "/c.txt");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(r.out, "5\n0 1\n1 0\n2 2\n");
  // With unmatched costs the expensive pairs are dropped and their costs counted.
  const auto u = test::runCommand(test::cliPath() + " assign " + dir +
                                  "/c.txt --row-unmatched 0.5 --col-unmatched 0.5");
  ASSERT_EQ(u.exitCode, 0) << u.err;
  // Only (1, 1) costs less than 0.5 + 0.5; the other 2 rows and 3 columns cost 0.5 each.
  EXPECT_EQ(u.out, "2.5\n1 1\n");
  {
    std::ofstream f(dir + "/bad.txt");
    f << "1 2 3\n4 5 6\n7 8\n";
  }
  const auto b = test::runCommand(test::cliPath() + " assign " + dir + "/bad.txt");
  EXPECT_EQ(b.exitCode, 1);
  EXPECT_NE(b.err.find(dir + "/bad.txt:3: row has 2 entries, the first row has 3"), std::string::npos) << b.err;
  {
    std::ofstream f(dir + "/nan.txt");
    f << "1 2\n4 nan\n";
  }
  const auto n = test::runCommand(test::cliPath() + " assign " + dir + "/nan.txt");
  EXPECT_EQ(n.exitCode, 1);
  EXPECT_NE(n.err.find(dir + "/nan.txt:2: NaN cost in column 1"), std::string::npos) << n.err;
  {
    std::ofstream f(dir + "/word.txt");
    f << "1 x\n";
  }
  const auto w = test::runCommand(test::cliPath() + " assign " + dir + "/word.txt");
  EXPECT_NE(w.err.find("word.txt:1: 'x' is not a number"), std::string::npos) << w.err;
  {
    std::ofstream f(dir + "/big.txt");
    f << "1 2\n3 4\n5 1e999\n";
  }
  const auto g = test::runCommand(test::cliPath() + " assign " + dir + "/big.txt");
  EXPECT_NE(g.err.find("big.txt:3: '1e999' is out of range"), std::string::npos) << g.err;
  {
    std::ofstream f(dir + "/forbidden.txt");
    f << "inf 1\n+inf INF\n";
  }
  const auto fb = test::runCommand(test::cliPath() + " assign " + dir + "/forbidden.txt");
  EXPECT_EQ(fb.exitCode, 0) << fb.err;
  EXPECT_EQ(fb.out, "1\n0 1\n");
  {
    std::ofstream f(dir + "/empty.txt");
  }
  const auto e = test::runCommand(test::cliPath() + " assign " + dir + "/empty.txt");
  EXPECT_EQ(e.exitCode, 0);
  EXPECT_EQ(e.out, "0\n");
}
