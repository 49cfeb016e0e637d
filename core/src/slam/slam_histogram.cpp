// Davison's depth histogram (slam_histogram.h).
#include "monoscope/slam_histogram.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "monoscope/error.h"

namespace monoscope {

HistogramOptions HistogramOptions::from(const SlamOptions& o) {
  HistogramOptions h;
  h.count = o.slam_hyp_count;
  h.min_depth_m = o.slam_hyp_min_depth;
  h.max_depth_m = o.slam_hyp_max_depth;
  if (o.slam_hyp_spacing == "uniform") h.spacing = Spacing::Uniform;
  else if (o.slam_hyp_spacing == "inverse") h.spacing = Spacing::Inverse;
  else throw Error("parameter 'slam_hyp_spacing' has no choice '" + o.slam_hyp_spacing + "'");
  if (o.slam_hyp_prior == "depth") h.prior = Prior::Depth;
  else if (o.slam_hyp_prior == "log") h.prior = Prior::Log;
  else if (o.slam_hyp_prior == "spacing") h.prior = Prior::Spacing;
  else throw Error("parameter 'slam_hyp_prior' has no choice '" + o.slam_hyp_prior + "'");
  h.prune = o.slam_hyp_prune;
  h.init_ratio = o.slam_init_ratio;
  h.init_min_hyps = o.slam_init_min_hyps;
  h.init_bounded = o.slam_init_bounded;
  return h;
}

void setDepthHypotheses(const HistogramOptions& h, SlamCandidate* c) {
  const int H = h.count;
  c->depth_m.resize(static_cast<std::size_t>(H));
  const double lo = h.min_depth_m, hi = h.max_depth_m;
  for (int k = 0; k < H; ++k) {
    const double u = static_cast<double>(k) / static_cast<double>(H - 1);
    c->depth_m[static_cast<std::size_t>(k)] =
        h.spacing == HistogramOptions::Spacing::Inverse ? 1.0 / (1.0 / lo + u * (1.0 / hi - 1.0 / lo))
                                         : lo + u * (hi - lo);
  }
  c->weight.assign(static_cast<std::size_t>(H), 1.0 / H);
  c->pruned.assign(static_cast<std::size_t>(H), 0);
  c->alive = H;
  histogramStatistics(h, *c);
}

double histogramPriorMass(const HistogramOptions& h, const SlamCandidate& c, std::size_t k) {
  // spacing: 1. depth: the cell's width in depth (a prior uniform in depth whatever the
  // spacing; 1 with uniform spacing). log: the cell's width over its depth (uniform in log depth).
  const std::size_t H = c.depth_m.size();
  if (h.prior == HistogramOptions::Prior::Spacing || H < 2) return 1.0;
  const bool log = h.prior == HistogramOptions::Prior::Log;
  if (!log && h.spacing == HistogramOptions::Spacing::Uniform) return 1.0;
  const double lo = c.depth_m[k == 0 ? 0 : k - 1], hi = c.depth_m[k + 1 == H ? k : k + 1];
  return log ? std::fabs(hi - lo) / c.depth_m[k] : std::fabs(hi - lo);
}

void histogramStatistics(const HistogramOptions& h, SlamCandidate& c) {
  const std::size_t H = c.depth_m.size();
  double sw = 0, m = 0, m2 = 0;
  for (std::size_t k = 0; k < H; ++k) {
    if (c.pruned[k]) continue;
    const double w = c.weight[k] * histogramPriorMass(h, c, k);
    sw += w;
    m += w * c.depth_m[k];
    m2 += w * c.depth_m[k] * c.depth_m[k];
  }
  if (!(sw > 0.0)) return;
  m /= sw;
  c.mean_depth_m = m;
  c.sigma_depth_m = std::sqrt(std::max(0.0, m2 / sw - m * m));
}

bool reweightHistogram(const HistogramOptions& h, SlamCandidate& c, const std::vector<double>& lw) {
  const std::size_t H = c.depth_m.size();
  double mx = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < H; ++k)
    if (!c.pruned[k]) mx = std::max(mx, lw[k]);
  if (!std::isfinite(mx)) {  // no hypothesis left with a likelihood (e.g. all behind the camera)
    std::fill(c.pruned.begin(), c.pruned.end(), 1);
    std::fill(c.weight.begin(), c.weight.end(), 0.0);
    c.alive = 0;
    return false;
  }
  double sum = 0.0;
  for (std::size_t k = 0; k < H; ++k) {
    if (c.pruned[k]) continue;
    c.weight[k] = std::isfinite(lw[k]) ? std::exp(lw[k] - mx) : 0.0;  // the largest is 1
    if (c.weight[k] < h.prune || c.weight[k] == 0.0) {
      c.pruned[k] = 1;
      c.weight[k] = 0.0;
    } else {
      sum += c.weight[k];
    }
  }
  c.alive = 0;
  for (std::size_t k = 0; k < H; ++k) {
    if (c.pruned[k]) continue;
    c.weight[k] /= sum;
    ++c.alive;
  }
  histogramStatistics(h, c);
  if (h.init_bounded && !c.pruned.empty() && !c.pruned.back()) return false;
  return c.alive >= h.init_min_hyps && c.mean_depth_m > 0.0 &&
         c.sigma_depth_m / c.mean_depth_m < h.init_ratio;
}

}  // namespace monoscope
