// The cloud's smoothed estimate at the end of a run (SlamFilter::smoothed, slam_filter.h).
#include "monoscope/slam_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "monoscope/error.h"

#include <map>

namespace monoscope {

SlamSmoothed SlamFilter::smoothed(double temper) const {
  if (!(temper >= 0.0 && temper <= 1.0))
    throw Error("SlamFilter::smoothed: temper must be in [0, 1], got " + std::to_string(temper));
  SlamSmoothed out;
  const std::size_t n = s_.poses.size();
  if (n == 0) return out;
  // Island weights pi_k from the tempered evidence; particle weights within each island.
  const std::vector<double> ev = islandLogEvidence();
  const std::size_t K = ev.size();
  double emax = -std::numeric_limits<double>::infinity();
  for (double e : ev) emax = std::max(emax, e);
  out.island_weights.assign(K, 0.0);
  double psum = 0.0;
  for (std::size_t k = 0; k < K; ++k) {
    // An island without mass gets none; tempering by 0 weighs the others alike.
    if (!std::isfinite(ev[k])) continue;
    psum += (out.island_weights[k] = std::exp(temper * (ev[k] - emax)));
  }
  if (!(psum > 0.0)) return out;
  for (auto& x : out.island_weights) x /= psum;
  std::vector<double> w(n, 0.0);
  for (std::size_t k = 0; k < K; ++k) {
    const std::size_t b = islandBegin(k), e = islandBegin(k + 1);
    double lmax = 0.0, sum = 0.0;
    if (out.island_weights[k] == 0.0 || !logMass(b, e, &lmax, &sum)) continue;
    for (std::size_t i = b; i < e; ++i)
      w[i] = out.island_weights[k] * std::exp(s_.logw[i] - lmax) / sum;
  }
  // The paths, newest first: one generation of distinct nodes at a time, each with the summed
  // weight of the particles whose path runs through it. Sums run in the order of the lowest
  // particle index through each node (never in address order), so the bits repeat.
  struct Through {
    const SlamPathNode* node;
    double w;
    std::size_t first;  // the lowest particle index whose path runs through node
  };
  std::vector<Through> gen;
  for (std::size_t i = 0; i < n; ++i)
    if (w[i] > 0.0 && s_.paths[i]) gen.push_back({s_.paths[i].get(), w[i], i});
  std::vector<TimedPose> rev;
  while (!gen.empty()) {
    std::sort(gen.begin(), gen.end(), [](const Through& a, const Through& b) {
      if (a.node != b.node) return std::less<const SlamPathNode*>()(a.node, b.node);
      return a.first < b.first;
    });
    std::size_t m = 0;
    for (std::size_t j = 0; j < gen.size(); ++j) {
      if (m > 0 && gen[m - 1].node == gen[j].node) gen[m - 1].w += gen[j].w;  // first stays lowest
      else gen[m++] = gen[j];
    }
    gen.resize(m);
    std::sort(gen.begin(), gen.end(),
              [](const Through& a, const Through& b) { return a.first < b.first; });
    double x = 0.0, y = 0.0, c = 0.0, sn = 0.0, ws = 0.0;
    for (const Through& g : gen) {
      x += g.w * g.node->pose.x;
      y += g.w * g.node->pose.y;
      c += g.w * std::cos(g.node->pose.beta);
      sn += g.w * std::sin(g.node->pose.beta);
      ws += g.w;
    }
    rev.push_back({gen.front().node->t, Pose2(x / ws, y / ws, std::atan2(sn, c))});
    std::size_t live = 0;
    for (const Through& g : gen)
      if (g.node->parent) gen[live++] = {g.node->parent.get(), g.w, g.first};
    // Paths recorded together end together; one that ends early leaves the others' weights.
    gen.resize(live);
  }
  out.path.assign(rev.rbegin(), rev.rend());
  // The maps: per id, the weighted first and second moments over the holders.
  struct Acc {
    double w = 0.0, wmax = -1.0;
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // sum w (C + mu mu^T)
    SlamLandmark heaviest;
    int observations = 0;
  };
  std::map<int, Acc> acc;
  for (std::size_t i = 0; i < n; ++i) {
    if (w[i] <= 0.0) continue;
    s_.maps[i].forEach([&](const SlamLandmark& l) {
      Acc& a = acc[l.id];
      a.w += w[i];
      a.m += w[i] * l.mean;
      a.second += w[i] * (l.cov + l.mean * l.mean.transpose());
      a.observations = std::max(a.observations, l.observations);
      if (w[i] > a.wmax) {
        a.wmax = w[i];
        a.heaviest = l;
      }
    });
  }
  for (auto& [id, a] : acc) {
    SlamLandmark l = a.heaviest;
    l.mean = a.m / a.w;
    l.cov = a.second / a.w - l.mean * l.mean.transpose();
    l.cov = 0.5 * (l.cov + l.cov.transpose());
    l.observations = a.observations;
    out.map.push_back(std::move(l));
  }
  return out;
}

}  // namespace monoscope
