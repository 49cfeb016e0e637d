// Feature matching: cost construction, gating, the Hungarian matcher and the baselines.
#include "monoscope/matching.h"

#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Dense>

#include "monoscope/error.h"

namespace monoscope {

ParamModule MatchOptions::paramModule() {
  return {"match", "Feature matching", MONOSCOPE_PARAM_DEFS(MONOSCOPE_MATCH_PARAMS, "match"), {}};
}

MatchOptions MatchOptions::fromParams(const ParamSet& p_) {
  MatchOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_MATCH_PARAMS)
  return o_;
}

void MatchOptions::toParams(ParamSet* p) const {
  ParamSet& p_ = *p;
  const MatchOptions& o_ = *this;
  MONOSCOPE_WRITE_PARAMS(MONOSCOPE_MATCH_PARAMS)
}

bool MatchOptions::IsValid(std::string* why_) const {
  const MatchOptions& o_ = *this;
  MONOSCOPE_VALIDATE_FIELDS(MONOSCOPE_MATCH_PARAMS)
  return true;
}

const std::vector<std::string>& matcherNames() {
  static const std::vector<std::string> names = {"hungarian", "hungarian-desc", "nn", "ratio",
                                                 "mutual"};
  return names;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string itemName(const char* what, std::size_t k) {
  std::ostringstream os;
  os << "matching: " << what << " " << k;
  return os.str();
}

using RowMajorF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

RowMajorF toEigen(const cv::Mat& m, bool normalize, const char* which) {
  RowMajorF e(m.rows, m.cols);
  for (int r = 0; r < m.rows; ++r) {
    const float* src = m.ptr<float>(r);
    double sq = 0.0;
    for (int c = 0; c < m.cols; ++c) {
      if (!std::isfinite(src[c]))
        throw Error(itemName(which, static_cast<std::size_t>(r)) +
                    ": descriptor has a non-finite value");
      sq += static_cast<double>(src[c]) * src[c];
    }
    const float scale = (normalize && sq > 0.0) ? static_cast<float>(1.0 / std::sqrt(sq)) : 1.0f;
    for (int c = 0; c < m.cols; ++c) e(r, c) = src[c] * scale;
  }
  return e;
}

void validate(const MatchInput& in, bool needSpatial) {
  const int n = in.landmark_desc.rows, m = in.feature_desc.rows;
  if (!in.landmark_desc.empty() && in.landmark_desc.type() != CV_32F)
    throw Error("matching: landmark descriptors must be CV_32F rows");
  if (!in.feature_desc.empty() && in.feature_desc.type() != CV_32F)
    throw Error("matching: feature descriptors must be CV_32F rows");
  if (n > 0 && m > 0 && in.landmark_desc.cols != in.feature_desc.cols)
    throw Error("matching: landmark descriptors have " + std::to_string(in.landmark_desc.cols) +
                " columns, feature descriptors " + std::to_string(in.feature_desc.cols));
  const bool spatial = !in.predicted_px.empty() || !in.innovation_cov_px2.empty() ||
                       !in.feature_px.empty();
  if (needSpatial && !spatial && n > 0 && m > 0)
    throw Error(
        "matching: the hungarian matcher needs predicted_px, innovation_cov_px2 and feature_px "
        "(use hungarian-desc for descriptors only)");
  if (spatial) {
    if (in.predicted_px.size() != static_cast<std::size_t>(n))
      throw Error("matching: predicted_px has " + std::to_string(in.predicted_px.size()) +
                  " entries for " + std::to_string(n) + " landmarks");
    if (in.innovation_cov_px2.size() != static_cast<std::size_t>(n))
      throw Error("matching: innovation_cov_px2 has " +
                  std::to_string(in.innovation_cov_px2.size()) + " entries for " +
                  std::to_string(n) + " landmarks");
    if (in.feature_px.size() != static_cast<std::size_t>(m))
      throw Error("matching: feature_px has " + std::to_string(in.feature_px.size()) +
                  " entries for " + std::to_string(m) + " features");
    for (std::size_t i = 0; i < in.predicted_px.size(); ++i) {
      if (!in.predicted_px[i].allFinite())
        throw Error(itemName("landmark", i) + ": predicted position is not finite");
      const Eigen::Matrix2d& S = in.innovation_cov_px2[i];
      const bool spd = S.allFinite() && std::fabs(S(0, 1) - S(1, 0)) <=
                                            1e-9 * (std::fabs(S(0, 0)) + std::fabs(S(1, 1))) &&
                       S(0, 0) > 0.0 && S.determinant() > 0.0;
      if (!spd)
        throw Error(itemName("landmark", i) +
                    ": innovation covariance is not symmetric positive definite");
    }
    for (std::size_t j = 0; j < in.feature_px.size(); ++j)
      if (!in.feature_px[j].allFinite())
        throw Error(itemName("feature", j) + ": position is not finite");
  }
  auto checkSigns = [](const std::vector<int>& s, int count, const char* what) {
    if (!s.empty() && s.size() != static_cast<std::size_t>(count))
      throw Error(std::string("matching: ") + what + " signs have " + std::to_string(s.size()) +
                  " entries for " + std::to_string(count));
    for (std::size_t k = 0; k < s.size(); ++k)
      if (s[k] < -1 || s[k] > 1)
        throw Error(itemName(what, k) + ": Laplacian sign must be -1, 0 or +1, got " +
                    std::to_string(s[k]));
  };
  checkSigns(in.landmark_sign, n, "landmark");
  checkSigns(in.feature_sign, m, "feature");
}

void setMaps(MatchResult* r) {
  r->landmark_to_feature.assign(static_cast<std::size_t>(r->landmarks), -1);
  r->feature_to_landmark.assign(static_cast<std::size_t>(r->features), -1);
  for (const Match& mt : r->matches) {
    r->landmark_to_feature[static_cast<std::size_t>(mt.landmark)] = mt.feature;
    int& back = r->feature_to_landmark[static_cast<std::size_t>(mt.feature)];
    if (back < 0 || mt.cost < r->cost(back, mt.feature)) back = mt.landmark;
  }
}

Match makeMatch(const MatchResult& r, int i, int j) {
  Match mt;
  mt.landmark = i;
  mt.feature = j;
  mt.cost = r.cost(i, j);
  mt.desc_dist = r.desc_dist(i, j);
  mt.mahal2 = r.mahal2.size() > 0 ? r.mahal2(i, j) : kNaN;
  return mt;
}

// Nearest and second-nearest allowed feature of each landmark by cost (ties: lowest index).
void nearestPerRow(const CostMatrix& c, std::vector<int>* best, std::vector<double>* d1,
                   std::vector<double>* d2) {
  const int n = static_cast<int>(c.rows()), m = static_cast<int>(c.cols());
  best->assign(static_cast<std::size_t>(n), -1);
  d1->assign(static_cast<std::size_t>(n), kInf);
  d2->assign(static_cast<std::size_t>(n), kInf);
  for (int i = 0; i < n; ++i) {
    double a = kInf, b = kInf;
    int ja = -1;
    for (int j = 0; j < m; ++j) {
      const double v = c(i, j);
      if (v < a) {
        b = a;
        a = v;
        ja = j;
      } else if (v < b) {
        b = v;
      }
    }
    (*best)[static_cast<std::size_t>(i)] = a < kInf ? ja : -1;
    (*d1)[static_cast<std::size_t>(i)] = a;
    (*d2)[static_cast<std::size_t>(i)] = b;
  }
}

}  // namespace

CostMatrix descriptorDistances(const cv::Mat& a, const cv::Mat& b, bool normalize) {
  if (a.rows == 0 || b.rows == 0) return CostMatrix(a.rows, b.rows);
  if (a.type() != CV_32F || b.type() != CV_32F || a.cols != b.cols)
    throw Error("matching: descriptors must be CV_32F rows of equal length");
  const RowMajorF ea = toEigen(a, normalize, "landmark");
  const RowMajorF eb = toEigen(b, normalize, "feature");
  const Eigen::VectorXf na = ea.rowwise().squaredNorm();
  const Eigen::VectorXf nb = eb.rowwise().squaredNorm();
  const RowMajorF dot = ea * eb.transpose();
  CostMatrix d(a.rows, b.rows);
  for (int i = 0; i < a.rows; ++i)
    for (int j = 0; j < b.rows; ++j) {
      const double sq = static_cast<double>(na(i)) + static_cast<double>(nb(j)) -
                        2.0 * static_cast<double>(dot(i, j));
      d(i, j) = sq > 0.0 ? std::sqrt(sq) : 0.0;
    }
  return d;
}

namespace {

// match_matcher as an enum, parsed once per call (the loops below never compare strings).
enum class Matcher { Hungarian, HungarianDesc, NearestNeighbour, Ratio, Mutual };
Matcher matcherKind(const std::string& name) {
  if (name == "hungarian") return Matcher::Hungarian;
  if (name == "hungarian-desc") return Matcher::HungarianDesc;
  if (name == "nn") return Matcher::NearestNeighbour;
  if (name == "ratio") return Matcher::Ratio;
  if (name == "mutual") return Matcher::Mutual;
  throw Error("parameter 'match_matcher' has no choice '" + name + "'");
}

}  // namespace

MatchResult matchFeatures(const MatchInput& in, const MatchOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw Error("matching: " + why);
  const std::string& name = o.match_matcher;
  const Matcher kind = matcherKind(name);
  const bool hungarian = kind == Matcher::Hungarian;
  // The spatial gate applies to the hungarian matcher, and to every baseline when
  // match_gate_baselines is on; only the hungarian matcher adds the spatial term to the cost.
  const bool gated = hungarian || o.match_gate_baselines;
  if (o.match_gate_baselines && !hungarian && in.predicted_px.empty() &&
      in.landmark_desc.rows > 0 && in.feature_desc.rows > 0)
    throw Error("matching: match_gate_baselines needs predicted_px, innovation_cov_px2 and "
                "feature_px (the gate is spatial)");
  validate(in, hungarian);

  MatchResult r;
  r.matcher = name;
  r.landmarks = in.landmark_desc.rows;
  r.features = in.feature_desc.rows;
  r.nonmatch_cost = o.match_nonmatch_cost;
  const int n = r.landmarks, m = r.features;
  r.desc_dist = descriptorDistances(in.landmark_desc, in.feature_desc, o.match_normalize_desc);
  r.gate.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(m), GateStatus::Allowed);
  const bool spatial = !in.predicted_px.empty() && n > 0 && m > 0;
  if (spatial) {
    r.mahal2.resize(n, m);
    for (int i = 0; i < n; ++i) {
      const Eigen::Matrix2d info = in.innovation_cov_px2[static_cast<std::size_t>(i)].inverse();
      const Eigen::Vector2d& z = in.predicted_px[static_cast<std::size_t>(i)];
      for (int j = 0; j < m; ++j) {
        const Eigen::Vector2d e = in.feature_px[static_cast<std::size_t>(j)] - z;
        r.mahal2(i, j) = e.dot(info * e);
      }
    }
  }
  r.cost.resize(n, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const std::size_t k = static_cast<std::size_t>(i) * static_cast<std::size_t>(m) +
                            static_cast<std::size_t>(j);
      const int si = in.landmark_sign.empty() ? 0 : in.landmark_sign[static_cast<std::size_t>(i)];
      const int sj = in.feature_sign.empty() ? 0 : in.feature_sign[static_cast<std::size_t>(j)];
      double c = o.match_w_desc * r.desc_dist(i, j);
      if (si != 0 && sj != 0 && si != sj) {
        r.gate[k] = GateStatus::SignMismatch;
      } else if (gated && r.mahal2(i, j) > o.match_gate_chi2) {
        r.gate[k] = GateStatus::OutsideGate;
      }
      if (hungarian) c += o.match_w_space * r.mahal2(i, j);
      r.cost(i, j) = r.gate[k] == GateStatus::Allowed ? c : kInf;
    }

  if (hungarian || kind == Matcher::HungarianDesc) {
    AssignmentOptions ao;
    ao.row_unmatched_cost = 0.5 * o.match_nonmatch_cost;
    ao.col_unmatched_cost = 0.5 * o.match_nonmatch_cost;
    const AssignmentResult a = solveAssignment(r.cost, ao);
    for (int i = 0; i < n; ++i) {
      const int j = a.row_to_col[static_cast<std::size_t>(i)];
      if (j >= 0) r.matches.push_back(makeMatch(r, i, j));
    }
    r.total_cost = a.total_cost;
    r.components = a.components;
  } else {
    std::vector<int> best;
    std::vector<double> d1, d2;
    nearestPerRow(r.cost, &best, &d1, &d2);
    std::vector<int> bestOfCol;
    if (kind == Matcher::Mutual) {
      // Each feature's nearest landmark (ties: lowest index).
      bestOfCol.assign(static_cast<std::size_t>(m), -1);
      for (int j = 0; j < m; ++j) {
        double a = kInf;
        for (int i = 0; i < n; ++i)
          if (r.cost(i, j) < a) {
            a = r.cost(i, j);
            bestOfCol[static_cast<std::size_t>(j)] = i;
          }
      }
    }
    for (int i = 0; i < n; ++i) {
      const int j = best[static_cast<std::size_t>(i)];
      if (j < 0) continue;
      if (kind == Matcher::Ratio && !(d1[static_cast<std::size_t>(i)] <
                               o.match_ratio * d2[static_cast<std::size_t>(i)]))
        continue;
      if (kind == Matcher::Mutual && bestOfCol[static_cast<std::size_t>(j)] != i) continue;
      r.matches.push_back(makeMatch(r, i, j));
      r.total_cost += r.cost(i, j);
    }
  }
  setMaps(&r);
  return r;
}

}  // namespace monoscope
