// Monoscope: optimal linear assignment (the Hungarian problem) for rectangular cost matrices.
//
//   CostMatrix C(n, m);                       // +inf (kForbiddenCost) = a forbidden pair
//   AssignmentOptions o;
//   o.row_unmatched_cost = o.col_unmatched_cost = 0.4;  // default +inf: match whenever possible
//   AssignmentResult r = solveAssignment(C, o);  // r.row_to_col[i], -1 = unmatched
//
// Minimises the matched pairs' costs plus the costs of the rows and columns left unmatched;
// with every unmatched cost +inf it is scipy's linear_sum_assignment, extended to infeasible
// inputs (a maximum matching of minimum cost). Shortest augmenting paths with potentials
// (Jonker-Volgenant; Crouse 2016 for rectangles), solved per connected component of the
// allowed pairs; deterministic, no threads. NaN or -inf entries throw Error naming the entry.
// The objective, the algorithm and the tests are described in docs/matching.md.
#pragma once

#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace monoscope {

// Row-major dense cost matrix; +inf marks a forbidden pair.
using CostMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr double kForbiddenCost = std::numeric_limits<double>::infinity();

struct AssignmentOptions {
  // Cost of leaving any row / any column unmatched; +inf = match whenever possible.
  double row_unmatched_cost = kForbiddenCost;
  double col_unmatched_cost = kForbiddenCost;
  // Per-row / per-column costs; when non-empty they replace the scalars above and must have
  // exactly one entry per row / column.
  std::vector<double> row_unmatched_costs;
  std::vector<double> col_unmatched_costs;
  // Split the allowed-pair graph into connected components (the result is optimal either
  // way; splitting is what makes gated problems fast). Off only to test the solver itself.
  bool split_components = true;
};

struct AssignmentResult {
  // Matched pairs' costs plus the finite unmatched costs of unmatched rows and columns.
  double total_cost = 0.0;
  // Matched pairs' costs only.
  double matched_cost = 0.0;
  int matched = 0;
  // Rows and columns left unmatched although their unmatched cost is +inf (only when no
  // assignment can match them all: forbidden pairs, or n != m).
  int unmatched_must_match = 0;
  std::vector<int> row_to_col;  // size n; -1 = unmatched
  std::vector<int> col_to_row;  // size m; -1 = unmatched
  int components = 0;           // connected components solved (those with >= 1 allowed pair)
  int largest_component = 0;    // rows + columns of the largest one

  // (row, col) pairs in increasing row order.
  std::vector<std::pair<int, int>> pairs() const;
};

// Solves the assignment problem for `cost`. Throws Error on NaN / -inf input.
AssignmentResult solveAssignment(const CostMatrix& cost, const AssignmentOptions& options = {});
// The same on a row-major buffer of rows x cols doubles.
AssignmentResult solveAssignment(const double* cost, int rows, int cols,
                                 const AssignmentOptions& options = {});

// Reads a cost matrix from whitespace-separated text: one row per line, every row with the
// same number of entries; "inf" (or "+inf", "infinity") marks a forbidden pair; blank lines
// and lines starting with '#' are skipped; an empty file is a 0 x 0 matrix. Throws Error
// "path:line: ..." for a malformed number, NaN, -inf or a row of the wrong length.
CostMatrix readCostMatrixText(const std::string& path);

}  // namespace monoscope
