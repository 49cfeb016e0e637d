// SURF's detector (Fast-Hessian): the scale-space layout, the box-filter responses per band of
// rows, the 3x3x3 non-maximum suppression with sub-pixel refinement, and the keypoint order.
// See features.h for the method and the conventions.
#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/core.hpp>

#include "features/surf_internal.h"
#include "monoscope/features.h"

namespace monoscope::surf_detail {

namespace {

constexpr int kBandRows = 32;          // NMS rows of one detection task
// Each box-filter response is divided by 2L²/9, the area of one positive Dxx lobe in the
// continuum limit: Bay's normalisation by the filter area L², times 4.5. Scale normalisation
// is exact (∝ 1/L²) and thresholds land close to OpenCV-contrib's, which divides every lobe
// by its own area (see features.h).
constexpr float kResponseNorm = 4.5f;

// ---------------------------------------------------------------- scale-space layout

struct OctaveLayout {
  int octave = 0;
  int step = 1;
  int gridRows = 0, gridCols = 0;
  int inc = 6;                       // filter-size increment between layers
  std::vector<LayerGeom> layers;     // intervals + 2
  std::vector<int> rowLo, rowHi, colLo, colHi;  // grid range where each layer's filter fits
};

int ceilDiv(int a, int b) { return a >= 0 ? (a + b - 1) / b : -((-a) / b); }
int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

std::vector<OctaveLayout> makeLayout(int w, int h, const SurfOptions& o) {
  std::vector<OctaveLayout> out;
  long base = 9;
  for (int oc = 0; oc < o.surf_octaves; ++oc) {
    OctaveLayout ol;
    ol.octave = oc;
    ol.step = o.surf_init_step << oc;
    ol.inc = 6 << oc;
    ol.gridRows = (h - 1) / ol.step + 1;
    ol.gridCols = (w - 1) / ol.step + 1;
    for (int k = 0; k < o.surf_intervals + 2; ++k) {
      LayerGeom g;
      g.L = static_cast<int>(base + static_cast<long>(k) * ol.inc);
      g.lobe = g.L / 3;
      g.invArea = kResponseNorm / (static_cast<float>(g.L) * static_cast<float>(g.L));
      ol.layers.push_back(g);
      const int hf = g.half();
      ol.rowLo.push_back(ceilDiv(hf, ol.step));
      ol.rowHi.push_back(floorDiv(h - 1 - hf, ol.step));
      ol.colLo.push_back(ceilDiv(hf, ol.step));
      ol.colHi.push_back(floorDiv(w - 1 - hf, ol.step));
    }
    out.push_back(ol);
    base += static_cast<long>(o.surf_intervals - 1) * ol.inc;
  }
  return out;
}

// ---------------------------------------------------------------- detection

struct BandTask {
  int octave;
  int r0, r1;  // NMS grid rows [r0, r1)
};

// Solves A x = b for a symmetric 3x3 A; false when (nearly) singular.
bool solve3(const double A[3][3], const double b[3], double x[3]) {
  const double c00 = A[1][1] * A[2][2] - A[1][2] * A[2][1];
  const double c01 = A[1][2] * A[2][0] - A[1][0] * A[2][2];
  const double c02 = A[1][0] * A[2][1] - A[1][1] * A[2][0];
  const double det = A[0][0] * c00 + A[0][1] * c01 + A[0][2] * c02;
  const double scale = std::fabs(A[0][0]) + std::fabs(A[1][1]) + std::fabs(A[2][2]);
  if (!(std::fabs(det) > 1e-12 * scale * scale * scale) || !std::isfinite(det)) return false;
  const double inv[3][3] = {
      {c00, A[0][2] * A[2][1] - A[0][1] * A[2][2], A[0][1] * A[1][2] - A[0][2] * A[1][1]},
      {c01, A[0][0] * A[2][2] - A[0][2] * A[2][0], A[0][2] * A[1][0] - A[0][0] * A[1][2]},
      {c02, A[0][1] * A[2][0] - A[0][0] * A[2][1], A[0][0] * A[1][1] - A[0][1] * A[1][0]}};
  for (int i = 0; i < 3; ++i)
    x[i] = (inv[i][0] * b[0] + inv[i][1] * b[1] + inv[i][2] * b[2]) / det;
  return true;
}

typedef float f32x4v __attribute__((vector_size(16)));
typedef std::int32_t i32x4v __attribute__((vector_size(16)));

inline f32x4v load4(const float* p) {
  f32x4v v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// Bit i set when m[i] exceeds t and its eight neighbours in the layer (rows a, m, b; columns
// i−1, i, i+1), for i = 0..7: the in-layer half of the 3x3x3 test, four lanes at a time.
// Reads m[-1..8], a[-1..8], b[-1..8]. A NaN never passes.
inline unsigned inLayerMaxima8(const float* a, const float* m, const float* b, float t) {
  unsigned bits = 0;
  const f32x4v tv = {t, t, t, t};
  for (int h = 0; h < 8; h += 4) {
    const f32x4v v = load4(m + h);
    i32x4v ok = (v > tv) & (v > load4(m + h - 1)) & (v > load4(m + h + 1));
    ok &= (v > load4(a + h - 1)) & (v > load4(a + h)) & (v > load4(a + h + 1));
    ok &= (v > load4(b + h - 1)) & (v > load4(b + h)) & (v > load4(b + h + 1));
    for (int i = 0; i < 4; ++i) bits |= (ok[i] ? 1u : 0u) << (h + i);
  }
  return bits;
}

void detectBand(const Integral& I, const OctaveLayout& ol, const BandTask& t, float threshold,
                const cv::Mat& mask, std::vector<cv::KeyPoint>* out) {
  const int nl = static_cast<int>(ol.layers.size());
  const int bandRows = t.r1 - t.r0 + 2;  // rows r0-1 .. r1
  const int cols = ol.gridCols;
  // Reused across tasks of the same thread: no allocation (and no page faults) per band. Every
  // entry the NMS reads is written first (see the comment in the loop below).
  thread_local std::vector<float> buf;
  const std::size_t need = static_cast<std::size_t>(nl) * bandRows * cols;
  if (buf.size() < need) buf.resize(need);
  auto row = [&](int k, int r) -> float* {
    return buf.data() + (static_cast<std::size_t>(k) * bandRows + (r - (t.r0 - 1))) * cols;
  };
  // Layer kk is read by the NMS of layers max(1, kk−1) .. kk+1, whose widest domain (plus its
  // one-sample ring) is where layer max(2, kk) fits: compute it there only.
  for (int kk = 0; kk < nl; ++kk) {
    const int ri = std::min(std::max(2, kk), nl - 1);
    const int ra = std::max(t.r0 - 1, ol.rowLo[ri]), rb = std::min(t.r1, ol.rowHi[ri]);
    const int c0 = ol.colLo[ri], n = ol.colHi[ri] - ol.colLo[ri] + 1;
    if (n <= 0) continue;
    for (int r = ra; r <= rb; ++r)
      surf_detail::hessianRow(I, ol.layers[kk], r * ol.step, ol.step, c0, n, row(kk, r) + c0);
  }
  const float thr = std::max(threshold, 0.0f);
  for (int k = 1; k + 1 < nl; ++k) {
    const int dLo = ol.rowLo[k + 1] + 1, dHi = ol.rowHi[k + 1] - 1;
    const int cLo = ol.colLo[k + 1] + 1, cHi = ol.colHi[k + 1] - 1;
    if (dLo > dHi || cLo > cHi) continue;
    const int ra = std::max(t.r0, dLo), rb = std::min(t.r1 - 1, dHi);
    for (int r = ra; r <= rb; ++r) {
      const float* m0 = row(k, r);
      const float* a = row(k, r - 1);
      const float* b = row(k, r + 1);
      for (int c0 = cLo; c0 <= cHi;) {
        unsigned bits;
        int width;
        if (c0 + 8 <= cHi + 1) {
          bits = inLayerMaxima8(a + c0, m0 + c0, b + c0, thr);
          width = 8;
        } else {
          const float v = m0[c0];
          bits = (v > thr && v > m0[c0 - 1] && v > m0[c0 + 1] && v > a[c0 - 1] && v > a[c0] &&
                  v > a[c0 + 1] && v > b[c0 - 1] && v > b[c0] && v > b[c0 + 1])
                     ? 1u
                     : 0u;
          width = 1;
        }
        for (; bits != 0; bits &= bits - 1) {
          const int c = c0 + __builtin_ctz(bits);
          const float v = m0[c];
          bool isMax = true;
          for (int kk = k - 1; kk <= k + 1 && isMax; kk += 2)
            for (int rr = r - 1; rr <= r + 1 && isMax; ++rr) {
              const float* q = row(kk, rr);
              if (!(v > q[c - 1] && v > q[c] && v > q[c + 1])) isMax = false;
            }
          if (!isMax) continue;
          // Sub-pixel, sub-scale: one Newton step of the quadratic through the 3x3x3 cube.
          const float* lo = row(k - 1, r);
          const float* hi = row(k + 1, r);
          const double gx = 0.5 * (m0[c + 1] - m0[c - 1]);
          const double gy = 0.5 * (b[c] - a[c]);
          const double gs = 0.5 * (hi[c] - lo[c]);
          const double dxx = m0[c + 1] + m0[c - 1] - 2.0 * v;
          const double dyy = b[c] + a[c] - 2.0 * v;
          const double dss = hi[c] + lo[c] - 2.0 * v;
          const double dxy = 0.25 * (b[c + 1] - b[c - 1] - a[c + 1] + a[c - 1]);
          const double dxs = 0.25 * (hi[c + 1] - hi[c - 1] - lo[c + 1] + lo[c - 1]);
          const double dys = 0.25 * (row(k + 1, r + 1)[c] - row(k + 1, r - 1)[c] -
                                     row(k - 1, r + 1)[c] + row(k - 1, r - 1)[c]);
          const double A[3][3] = {{dxx, dxy, dxs}, {dxy, dyy, dys}, {dxs, dys, dss}};
          const double g[3] = {-gx, -gy, -gs};
          double x[3];
          if (!solve3(A, g, x)) continue;
          if (!(std::fabs(x[0]) <= 1.0 && std::fabs(x[1]) <= 1.0 && std::fabs(x[2]) <= 1.0))
            continue;
          const float px = static_cast<float>((c + x[0]) * ol.step);
          const float py = static_cast<float>((r + x[1]) * ol.step);
          if (!mask.empty()) {
            const int mx = std::clamp(cvRound(px), 0, mask.cols - 1);
            const int my = std::clamp(cvRound(py), 0, mask.rows - 1);
            if (mask.at<std::uint8_t>(my, mx) == 0) continue;
          }
          const float size = static_cast<float>(ol.layers[k].L + x[2] * ol.inc);
          const float trace =
              surf_detail::hessianTrace(I, ol.layers[k], c * ol.step, r * ol.step);
          out->emplace_back(px, py, size, -1.0f, v, ol.octave, trace >= 0.0f ? 1 : -1);
        }
        c0 += width;
      }
    }
  }
}

}  // namespace

std::vector<cv::KeyPoint> detectKeypoints(const Integral& I, const SurfOptions& o,
                                          const cv::Mat& mask) {
  const std::vector<OctaveLayout> layout = makeLayout(I.width, I.height, o);
  std::vector<BandTask> tasks;
  for (const OctaveLayout& ol : layout) {
    if (ol.layers.size() < 3) continue;
    const int dLo = ol.rowLo[2] + 1, dHi = ol.rowHi[2] - 1;  // layer 1's NMS rows: the widest
    if (dLo > dHi || ol.colLo[2] + 1 > ol.colHi[2] - 1) continue;
    for (int r = dLo; r <= dHi; r += kBandRows)
      tasks.push_back({ol.octave, r, std::min(r + kBandRows, dHi + 1)});
  }
  std::vector<std::vector<cv::KeyPoint>> found(tasks.size());
  const float thr = static_cast<float>(o.surf_hessian_threshold);
  cv::parallel_for_(cv::Range(0, static_cast<int>(tasks.size())), [&](const cv::Range& rg) {
    for (int i = rg.start; i < rg.end; ++i)
      detectBand(I, layout[static_cast<std::size_t>(tasks[i].octave)], tasks[i], thr, mask,
                 &found[static_cast<std::size_t>(i)]);
  });
  std::vector<cv::KeyPoint> kps;
  std::size_t total = 0;
  for (const auto& f : found) total += f.size();
  kps.reserve(total);
  for (const auto& f : found) kps.insert(kps.end(), f.begin(), f.end());
  // Strongest first; ties broken by position and size so that the order is a pure function
  // of the image and the options.
  std::sort(kps.begin(), kps.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
    if (a.response != b.response) return a.response > b.response;
    if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
    if (a.pt.x != b.pt.x) return a.pt.x < b.pt.x;
    return a.size < b.size;
  });
  if (o.surf_max_keypoints > 0 && kps.size() > static_cast<std::size_t>(o.surf_max_keypoints))
    kps.resize(static_cast<std::size_t>(o.surf_max_keypoints));
  return kps;
}

}  // namespace monoscope::surf_detail
