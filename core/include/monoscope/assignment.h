// Monoscope: optimal linear assignment (the Hungarian problem) for rectangular cost matrices.
//
// Given an n x m cost matrix C (rows: e.g. landmarks, columns: e.g. observed features), find
// the assignment of rows to columns, each used at most once, of minimum total cost.
//
// * Forbidden pairs: an entry +inf is never chosen (a gated-out pair).
// * Unmatched costs: leaving row i unmatched costs r_i, leaving column j unmatched costs c_j.
//   The objective is  sum over matched (i, j) of C(i, j)  +  sum over unmatched rows of r_i
//   +  sum over unmatched columns of c_j.
//   An unmatched cost of +inf (the default) means "match this one whenever possible": the
//   solver first minimises the NUMBER of unmatched rows and columns whose cost is +inf, then
//   the total of the finite costs. With every unmatched cost +inf this is the classical
//   problem (scipy.optimize.linear_sum_assignment's: min(n, m) pairs of minimum total cost)
//   extended to infeasible inputs: a maximum-cardinality matching over the allowed pairs,
//   of minimum cost among those.
//   A pair with C(i, j) >= r_i + c_j (both finite) can never beat leaving both unmatched; on
//   equality the solver leaves them unmatched.
// * Algorithm: shortest augmenting paths with row and column potentials (Jonker and Volgenant
//   1987, in the rectangular form of Crouse 2016), O(n^2 m) for n <= m; square matrices
//   without forbidden entries first get Jonker-Volgenant's column reduction, reduction
//   transfer and augmenting row reduction. Finite unmatched costs are handled exactly by the
//   standard extension to an (n' + m') square problem with one "unmatched" column per row and
//   one "unmatched" row per column. Lexicographic costs (count of +inf penalties, finite
//   part) make the +inf unmatched costs exact, with no big-M constant.
// * Components: the bipartite graph of allowed pairs is split into connected components,
//   and each is solved on its own (a gated problem becomes many small ones). Rows and
//   columns without any allowed pair are left unmatched at once.
// * Determinism: no randomness, no threads, no hashing. Components are solved in order of
//   their smallest row (then column) index, rows and columns keep their order inside a
//   component, and among equally short augmenting paths the solver takes the one ending at
//   a free column, else the first found. The same matrix gives the same assignment, bit for
//   bit, every time.
// * Errors: a NaN or -inf entry, or a NaN / -inf unmatched cost, throws monoscope::Error
//   naming the entry.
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
