// Optimal linear assignment: see assignment.h for the problem, the semantics and the method.
#include "monoscope/assignment.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numeric>
#include <sstream>

#include "monoscope/error.h"

namespace monoscope {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- cost types: plain doubles, and lexicographic (penalty count, finite part) ----

struct Lex {
  double k = 0.0;  // number of +inf penalties (an exact small integer), or +inf = forbidden
  double x = 0.0;  // the finite part
};
inline Lex operator+(Lex a, Lex b) { return {a.k + b.k, a.x + b.x}; }
inline Lex operator-(Lex a, Lex b) { return {a.k - b.k, a.x - b.x}; }
inline bool operator<(Lex a, Lex b) { return a.k < b.k || (a.k == b.k && a.x < b.x); }
inline bool operator==(Lex a, Lex b) { return a.k == b.k && a.x == b.x; }

template <class T>
struct Traits;
template <>
struct Traits<double> {
  static double inf() { return kInf; }
  static double zero() { return 0.0; }
  static bool forbidden(double c) { return c == kInf; }
};
template <>
struct Traits<Lex> {
  static Lex inf() { return {kInf, 0.0}; }
  static Lex zero() { return {0.0, 0.0}; }
  static bool forbidden(Lex c) { return c.k == kInf; }
};

// ---- the solver on a dense row-major n x m matrix, n <= m ----

template <class T>
class DenseLap {
 public:
  DenseLap() = default;
  DenseLap(int n, int m, const T* c) : n_(n), m_(m), c_(c) {}
  void reset(int n, int m, const T* c) {
    n_ = n;
    m_ = m;
    c_ = c;
  }

  // Fills colOfRow (size n). Returns false when some row cannot be matched (forbidden pairs).
  // The scratch buffers are kept, so one object can solve many components.
  bool solve(bool jvInit, std::vector<int>* colOfRow) {
    u_.assign(static_cast<std::size_t>(n_), Traits<T>::zero());
    v_.assign(static_cast<std::size_t>(m_), Traits<T>::zero());
    colOfRow_.assign(static_cast<std::size_t>(n_), -1);
    rowOfCol_.assign(static_cast<std::size_t>(m_), -1);
    std::vector<int>& freeRows = freeRows_;
    if (jvInit && n_ == m_ && n_ > 1) {
      jonkerVolgenantInit(&freeRows);
    } else {
      freeRows.resize(static_cast<std::size_t>(n_));
      std::iota(freeRows.begin(), freeRows.end(), 0);
    }
    dist_.resize(static_cast<std::size_t>(m_));
    pred_.resize(static_cast<std::size_t>(m_));
    todo_.resize(static_cast<std::size_t>(m_));
    scannedCols_.reserve(static_cast<std::size_t>(m_));
    scannedRows_.reserve(static_cast<std::size_t>(n_));
    for (int r : freeRows)
      if (!augment(r)) return false;
    *colOfRow = colOfRow_;
    return true;
  }

 private:
  T cost(int i, int j) const {
    return c_[static_cast<std::size_t>(i) * static_cast<std::size_t>(m_) + static_cast<std::size_t>(j)];
  }

  // Jonker-Volgenant initialisation (square, no forbidden entries, doubles only): leaves the
  // invariant "every assigned row's column minimises c(i, j) - v(j) over j", so
  // u(i) = c(i, col(i)) - v(col(i)) makes the duals feasible and tight on assigned pairs.
  void jonkerVolgenantInit(std::vector<int>* freeRows) {
    const int n = n_;
    std::vector<int> matches(static_cast<std::size_t>(n), 0);
    // Column reduction, last column first (as in JV's paper).
    for (int j = n - 1; j >= 0; --j) {
      int imin = 0;
      T mn = cost(0, j);
      for (int i = 1; i < n; ++i) {
        const T cij = cost(i, j);
        if (cij < mn) {
          mn = cij;
          imin = i;
        }
      }
      v_[static_cast<std::size_t>(j)] = mn;
      if (++matches[static_cast<std::size_t>(imin)] == 1) {
        colOfRow_[static_cast<std::size_t>(imin)] = j;
        rowOfCol_[static_cast<std::size_t>(j)] = imin;
      } else {
        rowOfCol_[static_cast<std::size_t>(j)] = -1;
      }
    }
    // Reduction transfer from rows assigned once; rows assigned zero times are free.
    std::vector<int> freeList;
    for (int i = 0; i < n; ++i) {
      const auto is = static_cast<std::size_t>(i);
      if (matches[is] == 0) {
        freeList.push_back(i);
      } else if (matches[is] == 1) {
        const int j1 = colOfRow_[is];
        T mn = Traits<T>::inf();
        for (int j = 0; j < n; ++j) {
          if (j == j1) continue;
          const T r = cost(i, j) - v_[static_cast<std::size_t>(j)];
          if (r < mn) mn = r;
        }
        v_[static_cast<std::size_t>(j1)] = v_[static_cast<std::size_t>(j1)] - mn;
      }
    }
    // Augmenting row reduction, two passes, each bounded (floating-point ties could make the
    // re-processing of displaced rows run long; what is left goes to the augmentation).
    for (int pass = 0; pass < 2 && !freeList.empty(); ++pass) {
      std::vector<int> next;
      std::size_t k = 0;
      long budget = 8L * n + 16;
      while (k < freeList.size()) {
        if (--budget < 0) {
          for (; k < freeList.size(); ++k) next.push_back(freeList[k]);
          break;
        }
        const int i = freeList[k++];
        // The two smallest reduced costs c(i, j) - v(j) of the row (ties: lowest j first).
        const T* row = c_ + static_cast<std::size_t>(i) * static_cast<std::size_t>(n);
        const T* v = v_.data();
        T u1 = row[0] - v[0], u2 = Traits<T>::inf();
        int j1 = 0, j2 = -1;
        for (int j = 1; j < n; ++j) {
          const T r = row[j] - v[j];
          if (r < u2) {
            if (r < u1) {
              u2 = u1;
              j2 = j1;
              u1 = r;
              j1 = j;
            } else {
              u2 = r;
              j2 = j;
            }
          }
        }
        int i0 = rowOfCol_[static_cast<std::size_t>(j1)];
        const bool strict = u1 < u2;
        if (strict) {
          v_[static_cast<std::size_t>(j1)] = v_[static_cast<std::size_t>(j1)] - (u2 - u1);
        } else if (i0 >= 0) {
          j1 = j2;
          i0 = rowOfCol_[static_cast<std::size_t>(j1)];
        }
        if (i0 >= 0) {
          colOfRow_[static_cast<std::size_t>(i0)] = -1;
          if (strict) {
            freeList[--k] = i0;  // process the displaced row at once
          } else {
            next.push_back(i0);
          }
        }
        colOfRow_[static_cast<std::size_t>(i)] = j1;
        rowOfCol_[static_cast<std::size_t>(j1)] = i;
      }
      freeList.swap(next);
    }
    for (int i = 0; i < n; ++i) {
      const int j = colOfRow_[static_cast<std::size_t>(i)];
      if (j >= 0) u_[static_cast<std::size_t>(i)] = cost(i, j) - v_[static_cast<std::size_t>(j)];
    }
    *freeRows = freeList;
  }

  // One Dijkstra search on reduced costs from free row r0 to the nearest free column, then the
  // dual update and the augmentation along the path.
  bool augment(int r0) {
    const T inf = Traits<T>::inf();
    std::fill(dist_.begin(), dist_.end(), inf);
    std::iota(todo_.begin(), todo_.end(), 0);
    int nTodo = m_;
    scannedCols_.clear();
    scannedRows_.clear();
    T base = Traits<T>::zero();
    int i = r0;
    int sink = -1;
    while (sink < 0) {
      scannedRows_.push_back(i);
      const T* row = c_ + static_cast<std::size_t>(i) * static_cast<std::size_t>(m_);
      const T ui = u_[static_cast<std::size_t>(i)];
      T lowest = inf;
      int best = -1;
      bool bestFree = false;
      for (int k = 0; k < nTodo; ++k) {
        const int j = todo_[static_cast<std::size_t>(k)];
        const auto js = static_cast<std::size_t>(j);
        const T cij = row[js];
        if (!Traits<T>::forbidden(cij)) {
          const T r = base + cij - ui - v_[js];
          if (r < dist_[js]) {
            dist_[js] = r;
            pred_[js] = i;
          }
        }
        const T d = dist_[js];
        if (d < lowest) {
          lowest = d;
          best = k;
          bestFree = rowOfCol_[js] < 0;
        } else if (d == lowest && best >= 0 && !bestFree && rowOfCol_[js] < 0) {
          best = k;
          bestFree = true;
        }
      }
      if (best < 0) return false;  // every remaining column is out of reach
      const int j = todo_[static_cast<std::size_t>(best)];
      base = lowest;
      todo_[static_cast<std::size_t>(best)] = todo_[static_cast<std::size_t>(--nTodo)];
      scannedCols_.push_back(j);
      if (rowOfCol_[static_cast<std::size_t>(j)] < 0) {
        sink = j;
      } else {
        i = rowOfCol_[static_cast<std::size_t>(j)];
      }
    }
    // Dual update keeps reduced costs >= 0 and tight along the new matching.
    u_[static_cast<std::size_t>(r0)] = u_[static_cast<std::size_t>(r0)] + base;
    for (int r : scannedRows_) {
      if (r == r0) continue;
      const int jr = colOfRow_[static_cast<std::size_t>(r)];
      u_[static_cast<std::size_t>(r)] =
          u_[static_cast<std::size_t>(r)] + base - dist_[static_cast<std::size_t>(jr)];
    }
    for (int j : scannedCols_)
      v_[static_cast<std::size_t>(j)] =
          v_[static_cast<std::size_t>(j)] - (base - dist_[static_cast<std::size_t>(j)]);
    // Augment along the predecessor chain.
    int j = sink;
    while (true) {
      const int r = pred_[static_cast<std::size_t>(j)];
      rowOfCol_[static_cast<std::size_t>(j)] = r;
      std::swap(colOfRow_[static_cast<std::size_t>(r)], j);
      if (r == r0) break;
    }
    return true;
  }

  int n_ = 0, m_ = 0;
  const T* c_ = nullptr;
  std::vector<T> u_, v_, dist_;
  std::vector<int> colOfRow_, rowOfCol_, pred_, todo_, scannedCols_, scannedRows_, freeRows_;
};

// ---- components ----

struct UnionFind {
  explicit UnionFind(int n) : parent(static_cast<std::size_t>(n)) {
    std::iota(parent.begin(), parent.end(), 0);
  }
  int find(int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      parent[static_cast<std::size_t>(x)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
      x = parent[static_cast<std::size_t>(x)];
    }
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a > b) std::swap(a, b);
    parent[static_cast<std::size_t>(b)] = a;  // the smaller index is the root
  }
  std::vector<int> parent;
};

std::string entryName(int i, int j) {
  std::ostringstream os;
  os << "cost matrix entry (row " << i << ", column " << j << ")";
  return os.str();
}

void checkUnmatched(const std::vector<double>& v, const char* what) {
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (std::isnan(v[k]) || v[k] == -kInf) {
      std::ostringstream os;
      os << "assignment: " << what << " unmatched cost " << k << " is "
         << (std::isnan(v[k]) ? "NaN" : "-inf") << "; it must be finite or +inf";
      throw Error(os.str());
    }
  }
}

// Scratch kept across the components of one solve.
struct Workspace {
  DenseLap<double> lap;
  std::vector<double> sub;
  std::vector<int> colOfRow;
};

// Solves one component: rows R, columns K of the full n x m matrix. Writes into rowToCol.
void solveComponent(const double* data, int n, int m, const int* R, int a, const int* K, int b,
                    const std::vector<double>& rowU, const std::vector<double>& colU,
                    const std::vector<char>& allowed, bool everyAllowed, Workspace* ws,
                    std::vector<int>* rowToCol) {
  const int nAll = n;
  auto entry = [&](int ia, int jb) -> double {
    const std::size_t idx = static_cast<std::size_t>(R[static_cast<std::size_t>(ia)]) *
                                static_cast<std::size_t>(m) +
                            static_cast<std::size_t>(K[static_cast<std::size_t>(jb)]);
    return (everyAllowed || allowed[idx]) ? data[idx] : kInf;
  };
  bool rowsAllInf = true, colsAllInf = true, rowsAllFinite = true, colsAllFinite = true;
  for (int ia = 0; ia < a; ++ia) {
    const bool f = std::isfinite(rowU[static_cast<std::size_t>(R[ia])]);
    rowsAllInf = rowsAllInf && !f;
    rowsAllFinite = rowsAllFinite && f;
  }
  for (int jb = 0; jb < b; ++jb) {
    const bool f = std::isfinite(colU[static_cast<std::size_t>(K[jb])]);
    colsAllInf = colsAllInf && !f;
    colsAllFinite = colsAllFinite && f;
  }

  auto assign = [&](int ia, int jb) {
    (*rowToCol)[static_cast<std::size_t>(R[static_cast<std::size_t>(ia)])] =
        K[static_cast<std::size_t>(jb)];
  };

  // One row or one column (most components of a gated problem): take the best allowed
  // pair, measured against leaving the other side unmatched (ties: the first).
  if ((a == 1 || b == 1) && ((rowsAllInf && colsAllInf) || (rowsAllFinite && colsAllFinite))) {
    const bool fin = rowsAllFinite;
    double best = kInf;
    int bi = -1, bj = -1;
    for (int i = 0; i < a; ++i)
      for (int j = 0; j < b; ++j) {
        const double c = entry(i, j);
        if (c == kInf) continue;
        const double other = !fin ? 0.0
                             : a == 1 ? colU[static_cast<std::size_t>(K[static_cast<std::size_t>(j)])]
                                      : rowU[static_cast<std::size_t>(R[static_cast<std::size_t>(i)])];
        if (c - other < best) {
          best = c - other;
          bi = i;
          bj = j;
        }
      }
    if (bi >= 0) assign(bi, bj);  // allowed pairs always beat leaving both unmatched
    return;
  }

  if (rowsAllInf && colsAllInf) {
    // The classical problem on the smaller side; transpose when a > b.
    const bool tr = a > b;
    const int nr = tr ? b : a, mm = tr ? a : b;
    std::vector<int>& colOfRow = ws->colOfRow;
    if (everyAllowed && !tr && a == nAll && b == m) {
      // The whole matrix, dense: solve in place, no copy.
      ws->lap.reset(nr, mm, data);
      ws->lap.solve(true, &colOfRow);
      for (int i = 0; i < nr; ++i) assign(i, colOfRow[static_cast<std::size_t>(i)]);
      return;
    }
    std::vector<double>& sub = ws->sub;
    sub.resize(static_cast<std::size_t>(nr) * static_cast<std::size_t>(mm));
    bool anyForbidden = false;
    for (int i = 0; i < nr; ++i)
      for (int j = 0; j < mm; ++j) {
        const double c = tr ? entry(j, i) : entry(i, j);
        anyForbidden = anyForbidden || c == kInf;
        sub[static_cast<std::size_t>(i) * static_cast<std::size_t>(mm) + static_cast<std::size_t>(j)] = c;
      }
    ws->lap.reset(nr, mm, sub.data());
    if (ws->lap.solve(!anyForbidden, &colOfRow)) {
      for (int i = 0; i < nr; ++i) {
        const int j = colOfRow[static_cast<std::size_t>(i)];
        if (tr) assign(j, i); else assign(i, j);
      }
      return;
    }
    // Infeasible: lexicographic costs, a forbidden pair counts as one unmatched row, then
    // such pairs are dropped: maximum cardinality first, minimum cost second.
    std::vector<Lex> lex(sub.size());
    for (std::size_t k = 0; k < sub.size(); ++k)
      lex[k] = sub[k] == kInf ? Lex{1.0, 0.0} : Lex{0.0, sub[k]};
    DenseLap<Lex> lapLex(nr, mm, lex.data());
    if (!lapLex.solve(false, &colOfRow)) throw Error("assignment: internal error (lexicographic problem infeasible)");
    for (int i = 0; i < nr; ++i) {
      const int j = colOfRow[static_cast<std::size_t>(i)];
      if (sub[static_cast<std::size_t>(i) * static_cast<std::size_t>(mm) + static_cast<std::size_t>(j)] == kInf) continue;
      if (tr) assign(j, i); else assign(i, j);
    }
    return;
  }

  // Unmatched costs: the (a + b) square extension. Rows 0..a-1 real, a..a+b-1 "column k
  // unmatched"; columns 0..b-1 real, b..b+a-1 "row i unmatched".
  const int N = a + b;
  auto build = [&](auto zero, auto fromUnmatched, auto fromPair, auto forbidden) {
    using T = decltype(zero);
    std::vector<T> big(static_cast<std::size_t>(N) * static_cast<std::size_t>(N), forbidden);
    auto at = [&](int i, int j) -> T& {
      return big[static_cast<std::size_t>(i) * static_cast<std::size_t>(N) + static_cast<std::size_t>(j)];
    };
    for (int i = 0; i < a; ++i) {
      for (int j = 0; j < b; ++j) {
        const double c = entry(i, j);
        if (c != kInf) at(i, j) = fromPair(c);
      }
      at(i, b + i) = fromUnmatched(rowU[static_cast<std::size_t>(R[static_cast<std::size_t>(i)])]);
    }
    for (int j = 0; j < b; ++j) {
      at(a + j, j) = fromUnmatched(colU[static_cast<std::size_t>(K[static_cast<std::size_t>(j)])]);
      for (int i = 0; i < a; ++i) at(a + j, b + i) = zero;
    }
    return big;
  };
  std::vector<int> colOfRow;
  if (rowsAllFinite && colsAllFinite) {
    auto big = build(0.0, [](double u) { return u; }, [](double c) { return c; }, kInf);
    DenseLap<double> lap(N, N, big.data());
    if (!lap.solve(false, &colOfRow)) throw Error("assignment: internal error (extended problem infeasible)");
  } else {
    auto big = build(
        Lex{0.0, 0.0},
        [](double u) { return std::isfinite(u) ? Lex{0.0, u} : Lex{1.0, 0.0}; },
        [](double c) { return Lex{0.0, c}; }, Lex{kInf, 0.0});
    DenseLap<Lex> lap(N, N, big.data());
    if (!lap.solve(false, &colOfRow)) throw Error("assignment: internal error (extended problem infeasible)");
  }
  for (int i = 0; i < a; ++i) {
    const int j = colOfRow[static_cast<std::size_t>(i)];
    if (j < b) assign(i, j);
  }
}

}  // namespace

std::vector<std::pair<int, int>> AssignmentResult::pairs() const {
  std::vector<std::pair<int, int>> p;
  for (std::size_t i = 0; i < row_to_col.size(); ++i)
    if (row_to_col[i] >= 0) p.emplace_back(static_cast<int>(i), row_to_col[i]);
  return p;
}

AssignmentResult solveAssignment(const CostMatrix& cost, const AssignmentOptions& options) {
  return solveAssignment(cost.data(), static_cast<int>(cost.rows()), static_cast<int>(cost.cols()),
                         options);
}

AssignmentResult solveAssignment(const double* data, int n, int m,
                                 const AssignmentOptions& o) {
  if (n < 0 || m < 0) throw Error("assignment: negative matrix size");
  if (!o.row_unmatched_costs.empty() && static_cast<int>(o.row_unmatched_costs.size()) != n)
    throw Error("assignment: row_unmatched_costs has " +
                std::to_string(o.row_unmatched_costs.size()) + " entries for " +
                std::to_string(n) + " rows");
  if (!o.col_unmatched_costs.empty() && static_cast<int>(o.col_unmatched_costs.size()) != m)
    throw Error("assignment: col_unmatched_costs has " +
                std::to_string(o.col_unmatched_costs.size()) + " entries for " +
                std::to_string(m) + " columns");
  const std::vector<double> rowU = o.row_unmatched_costs.empty()
                                       ? std::vector<double>(static_cast<std::size_t>(n), o.row_unmatched_cost)
                                       : o.row_unmatched_costs;
  const std::vector<double> colU = o.col_unmatched_costs.empty()
                                       ? std::vector<double>(static_cast<std::size_t>(m), o.col_unmatched_cost)
                                       : o.col_unmatched_costs;
  checkUnmatched(rowU, "row");
  checkUnmatched(colU, "column");

  // One pass: validate, find the allowed pairs (finite, and cheaper than leaving both
  // unmatched: c < r_i + c_j, which is false for +inf and NaN) and join their components.
  const std::size_t total = static_cast<std::size_t>(n) * static_cast<std::size_t>(m);
  std::vector<double> colThresh(static_cast<std::size_t>(m));
  AssignmentResult res;
  res.row_to_col.assign(static_cast<std::size_t>(n), -1);
  res.col_to_row.assign(static_cast<std::size_t>(m), -1);
  std::vector<char> allowed(total);
  bool everyAllowed = true, bad = false;
  UnionFind uf(o.split_components ? n + m : 0);
  std::vector<char> touched(static_cast<std::size_t>(n + m), 0);  // has an allowed pair
  const std::vector<double> infThresh(static_cast<std::size_t>(m), kInf);
  for (int i = 0; i < n; ++i) {
    const double ru = rowU[static_cast<std::size_t>(i)];
    const double* thresh = infThresh.data();
    if (std::isfinite(ru)) {
      for (int j = 0; j < m; ++j) {
        const double cu = colU[static_cast<std::size_t>(j)];
        colThresh[static_cast<std::size_t>(j)] = std::isfinite(cu) ? ru + cu : kInf;
      }
      thresh = colThresh.data();
    }
    const double* row = data + static_cast<std::size_t>(i) * static_cast<std::size_t>(m);
    char* mask = allowed.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(m);
    bool rowAll = true;
    for (int j = 0; j < m; ++j) {
      const double c = row[j];
      const bool ok = c < thresh[j];
      bad |= !(c > -kInf);  // NaN or -inf
      mask[j] = static_cast<char>(ok);
      rowAll &= ok;
    }
    everyAllowed &= rowAll;
  }
  if (!bad && !everyAllowed && o.split_components) {
    for (int i = 0; i < n; ++i) {
      const char* mask = allowed.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(m);
      for (int j = 0; j < m; ++j)
        if (mask[j]) {
          uf.unite(i, n + j);
          touched[static_cast<std::size_t>(i)] = 1;
          touched[static_cast<std::size_t>(n + j)] = 1;
        }
    }
  }
  if (bad) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) {
        const double c = data[static_cast<std::size_t>(i) * static_cast<std::size_t>(m) + static_cast<std::size_t>(j)];
        if (std::isnan(c)) throw Error("assignment: " + entryName(i, j) + " is NaN");
        if (c == -kInf)
          throw Error("assignment: " + entryName(i, j) + " is -inf; costs must be finite or +inf (forbidden)");
      }
  }

  // Components, as a flat list of members grouped by component (rows first, each in
  // increasing order), ordered by their smallest member.
  Workspace ws;
  if (n > 0 && m > 0) {
    if (everyAllowed || !o.split_components) {
      std::vector<int> R(static_cast<std::size_t>(n)), K(static_cast<std::size_t>(m));
      std::iota(R.begin(), R.end(), 0);
      std::iota(K.begin(), K.end(), 0);
      solveComponent(data, n, m, R.data(), n, K.data(), m, rowU, colU, allowed, everyAllowed, &ws,
                     &res.row_to_col);
      res.components = 1;
      res.largest_component = n + m;
    } else {
      // Elements without any allowed pair (untouched) stay unmatched.
      std::vector<int> compOf(static_cast<std::size_t>(n + m), -1), rowCount, colCount;
      int nComp = 0;
      for (int x = 0; x < n + m; ++x) {
        if (!touched[static_cast<std::size_t>(x)]) continue;
        const int root = uf.find(x);
        if (compOf[static_cast<std::size_t>(root)] < 0) {
          compOf[static_cast<std::size_t>(root)] = nComp++;
          rowCount.push_back(0);
          colCount.push_back(0);
        }
        const int c = compOf[static_cast<std::size_t>(root)];
        compOf[static_cast<std::size_t>(x)] = c;
        if (x < n) ++rowCount[static_cast<std::size_t>(c)]; else ++colCount[static_cast<std::size_t>(c)];
      }
      std::vector<int> rowStart(static_cast<std::size_t>(nComp) + 1, 0), colStart(static_cast<std::size_t>(nComp) + 1, 0);
      for (int c = 0; c < nComp; ++c) {
        rowStart[static_cast<std::size_t>(c) + 1] = rowStart[static_cast<std::size_t>(c)] + rowCount[static_cast<std::size_t>(c)];
        colStart[static_cast<std::size_t>(c) + 1] = colStart[static_cast<std::size_t>(c)] + colCount[static_cast<std::size_t>(c)];
      }
      std::vector<int> rows(static_cast<std::size_t>(rowStart.back())), cols(static_cast<std::size_t>(colStart.back()));
      std::vector<int> rowFill(rowStart.begin(), rowStart.end() - 1), colFill(colStart.begin(), colStart.end() - 1);
      for (int x = 0; x < n + m; ++x) {
        const int c = compOf[static_cast<std::size_t>(x)];
        if (c < 0) continue;
        if (x < n) rows[static_cast<std::size_t>(rowFill[static_cast<std::size_t>(c)]++)] = x;
        else cols[static_cast<std::size_t>(colFill[static_cast<std::size_t>(c)]++)] = x - n;
      }
      for (int c = 0; c < nComp; ++c) {
        const int a = rowCount[static_cast<std::size_t>(c)], b = colCount[static_cast<std::size_t>(c)];
        solveComponent(data, n, m, rows.data() + rowStart[static_cast<std::size_t>(c)], a,
                       cols.data() + colStart[static_cast<std::size_t>(c)], b, rowU, colU, allowed,
                       false, &ws, &res.row_to_col);
        res.largest_component = std::max(res.largest_component, a + b);
      }
      res.components = nComp;
    }
  }

  // Totals, from the original data.
  for (int i = 0; i < n; ++i) {
    const int j = res.row_to_col[static_cast<std::size_t>(i)];
    if (j >= 0) {
      res.col_to_row[static_cast<std::size_t>(j)] = i;
      res.matched_cost += data[static_cast<std::size_t>(i) * static_cast<std::size_t>(m) + static_cast<std::size_t>(j)];
      ++res.matched;
    }
  }
  res.total_cost = res.matched_cost;
  for (int i = 0; i < n; ++i) {
    if (res.row_to_col[static_cast<std::size_t>(i)] >= 0) continue;
    const double u = rowU[static_cast<std::size_t>(i)];
    if (std::isfinite(u)) res.total_cost += u; else ++res.unmatched_must_match;
  }
  for (int j = 0; j < m; ++j) {
    if (res.col_to_row[static_cast<std::size_t>(j)] >= 0) continue;
    const double u = colU[static_cast<std::size_t>(j)];
    if (std::isfinite(u)) res.total_cost += u; else ++res.unmatched_must_match;
  }
  return res;
}

CostMatrix readCostMatrixText(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw Error(path + ": cannot open cost matrix file");
  std::vector<double> values;
  long cols = -1, rows = 0, lineNo = 0;
  std::string line;
  while (std::getline(f, line)) {
    ++lineNo;
    std::istringstream is(line);
    std::string tok;
    long count = 0;
    while (is >> tok) {
      if (count == 0 && tok[0] == '#') break;
      errno = 0;
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0')
        throw Error(fileLineMessage(path, lineNo, "'" + tok + "' is not a number (use inf for a forbidden pair)"));
      if (errno == ERANGE && std::isinf(v))
        throw Error(fileLineMessage(path, lineNo, "'" + tok + "' is out of range (write inf for a forbidden pair)"));
      if (std::isnan(v)) throw Error(fileLineMessage(path, lineNo, "NaN cost in column " + std::to_string(count)));
      if (v == -kInf) throw Error(fileLineMessage(path, lineNo, "-inf cost in column " + std::to_string(count) + "; costs must be finite or inf (forbidden)"));
      values.push_back(v);
      ++count;
    }
    if (count == 0) continue;
    if (cols >= 0 && count != cols)
      throw Error(fileLineMessage(path, lineNo, "row has " + std::to_string(count) +
                                                    " entries, the first row has " + std::to_string(cols)));
    cols = count;
    ++rows;
  }
  if (f.bad()) throw Error(path + ": read error");
  if (rows == 0) return CostMatrix(0, 0);
  CostMatrix c(rows, cols);
  std::copy(values.begin(), values.end(), c.data());
  return c;
}

}  // namespace monoscope
