// SURF and U-SURF: detector (Fast-Hessian), orientation and descriptor. See features.h for
// the method and the conventions.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>

#include <emmintrin.h>

#include <opencv2/core.hpp>

#include "features/surf_internal.h"
#include "monoscope/error.h"
#include "monoscope/features.h"

namespace monoscope {

using surf_detail::Integral;
using surf_detail::LayerGeom;

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr float kPi = 3.14159265358979323846f;
constexpr int kBandRows = 32;          // NMS rows of one detection task
constexpr float kMaxDescribeSize = 6000.0f;  // keeps every Haar box below 2^32/255 pixels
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

// ---------------------------------------------------------------- Haar responses

// Haar wavelets centred on pixel (x, y): dx = right half − left half, dy = bottom − top, each
// half h x (2h+1) pixels, the centre column (row) left out so the wavelet is symmetric about
// the pixel (for h = 1, a central difference over three rows). Its support, 2h+1 ≈ 2s+1, is
// a little wider than an even 2h box, which makes small-scale descriptors markedly more
// stable (measured: bikes shrunk 2.5x, descriptor inliers 0.73 against 0.65). Twelve reads.
// Caller guarantees x−h >= 0, x+h+1 <= width, same for y.
inline void haar(const Integral& I, int x, int y, int h, int* dx, int* dy) {
  const std::uint32_t* p = I.ptr();
  const std::size_t st = I.stride;
  const std::uint32_t* r0 = p + static_cast<std::size_t>(y - h) * st;
  const std::uint32_t* r1 = p + static_cast<std::size_t>(y) * st;
  const std::uint32_t* r2 = p + static_cast<std::size_t>(y + 1) * st;
  const std::uint32_t* r3 = p + static_cast<std::size_t>(y + h + 1) * st;
  const int x0 = x - h, x1 = x, x2 = x + 1, x3 = x + h + 1;
  const std::uint32_t right = r3[x3] - r0[x3] - r3[x2] + r0[x2];
  const std::uint32_t left = r3[x1] - r0[x1] - r3[x0] + r0[x0];
  const std::uint32_t bottom = r3[x3] - r2[x3] - r3[x0] + r2[x0];
  const std::uint32_t top = r1[x3] - r0[x3] - r1[x0] + r0[x0];
  *dx = static_cast<std::int32_t>(right - left);
  *dy = static_cast<std::int32_t>(bottom - top);
}

inline bool haarInside(const Integral& I, int x, int y, int h) {
  return x - h >= 0 && y - h >= 0 && x + h + 1 <= I.width && y + h + 1 <= I.height;
}

// ---------------------------------------------------------------- orientation

// The 113 points (a, b) of the integer grid with a² + b² <= 36, row by row (a = −6..6, b
// from −halfWidth[a+6] to +halfWidth[a+6]), and their Gaussian weights.
struct OriTable {
  int n = 0;
  std::array<int, 13> halfWidth{};
  std::array<float, 113> w{};
  OriTable() {
    const float sigma = 2.0f;  // in units of s (Bay et al. 2008: σ = 2s)
    for (int a = -6; a <= 6; ++a) {
      int hw = 0;
      while ((hw + 1) * (hw + 1) + a * a <= 36) ++hw;
      halfWidth[static_cast<std::size_t>(a + 6)] = hw;
      for (int b = -hw; b <= hw; ++b)
        w[static_cast<std::size_t>(n++)] =
            std::exp(-static_cast<float>(a * a + b * b) / (2.0f * sigma * sigma));
    }
  }
};
const OriTable& oriTable() {
  static const OriTable t;
  return t;
}

// cos and sin of φ = 5°·q, q = 0..71.
struct CircleTable {
  std::array<double, 72> cos{}, sin{};
  CircleTable() {
    for (int q = 0; q < 72; ++q) {
      cos[static_cast<std::size_t>(q)] = std::cos(q * (3.14159265358979323846 / 36.0));
      sin[static_cast<std::size_t>(q)] = std::sin(q * (3.14159265358979323846 / 36.0));
    }
  }
};
const CircleTable& circleTable() {
  static const CircleTable t;
  return t;
}

// Haar responses of side 2h at the continuous position (x, y), the box corners read at
// sub-pixel positions: every corner has the same fractional offset (h is whole), so the
// response is the bilinear blend of the four whole-pixel responses around it, i.e. exact
// area-weighted box sums (computed in integers, blended in float). Smooth in the position,
// which keeps small-scale orientations stable under rotation and scaling. The four shifted
// responses are computed at once in 4-lane vectors from pairs of adjacent entries.
typedef std::uint32_t u32x4 __attribute__((vector_size(16)));
typedef std::int32_t i32x4 __attribute__((vector_size(16)));
typedef float f32x4 __attribute__((vector_size(16)));

// Lanes: shift (a, b) = (0,0), (1,0), (0,1), (1,1) of the entry (row0, col).
inline u32x4 corner4(const std::uint32_t* row0, const std::uint32_t* row1, int col) {
  // Two 64-bit loads joined in registers ((row, col) and (row, col+1) of two consecutive rows);
  // assembling them through memory would stall on store forwarding.
  const __m128i a = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(row0 + col));
  const __m128i b = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(row1 + col));
  return reinterpret_cast<u32x4>(_mm_unpacklo_epi64(a, b));
}

// The six integral rows and the vertical blend weight of one row of samples at height y.
struct SubpixelRows {
  const std::uint32_t* r[6];
  float fv;
  int iv;
};
inline SubpixelRows subpixelRows(const Integral& I, float y, int h) {
  SubpixelRows R;
  const float v = y + 0.5f;  // integral-image coordinate
  R.iv = cvFloor(v);
  R.fv = v - static_cast<float>(R.iv);
  const int rows[6] = {R.iv - h, R.iv - h + 1, R.iv, R.iv + 1, R.iv + h, R.iv + h + 1};
  // A row outside the integral image (the caller then skips the sample, see below) points at
  // the nearest row instead of outside the buffer (pointer overflow; UBSan).
  for (int i = 0; i < 6; ++i)
    R.r[i] = I.ptr() + static_cast<std::size_t>(std::clamp(rows[i], 0, I.height)) * I.stride;
  return R;
}
// Caller guarantees iv−h >= 0, iv+h+1 <= height and floor(x+0.5)−h >= 0,
// floor(x+0.5)+h+1 <= width.
inline void haarSubpixel(const SubpixelRows& R, float x, int h, float* dx, float* dy) {
  const float u = x + 0.5f;
  const int iu = cvFloor(u);
  const float fu = u - static_cast<float>(iu), fv = R.fv;
  const int c0 = iu - h, c1 = iu, c2 = iu + h;
  const u32x4 C00 = corner4(R.r[0], R.r[1], c0), C01 = corner4(R.r[0], R.r[1], c1),
              C02 = corner4(R.r[0], R.r[1], c2);
  const u32x4 C10 = corner4(R.r[2], R.r[3], c0), C12 = corner4(R.r[2], R.r[3], c2);
  const u32x4 C20 = corner4(R.r[4], R.r[5], c0), C21 = corner4(R.r[4], R.r[5], c1),
              C22 = corner4(R.r[4], R.r[5], c2);
  const u32x4 rx = (C22 - C02 - C21 + C01) - (C21 - C01 - C20 + C00);
  const u32x4 ry = (C22 - C12 - C20 + C10) - (C12 - C02 - C10 + C00);
  const f32x4 fx = __builtin_convertvector(reinterpret_cast<i32x4>(rx), f32x4);
  const f32x4 fy = __builtin_convertvector(reinterpret_cast<i32x4>(ry), f32x4);
  const f32x4 w = {(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv};
  const f32x4 px = fx * w, py = fy * w;
  *dx = (px[0] + px[1]) + (px[2] + px[3]);
  *dy = (py[0] + py[1]) + (py[2] + py[3]);
}

// The wavelets of haar() at the continuous position (x + gx, y + gy), 0 <= gx, gy < 1: the
// bilinear blend of the four whole-pixel responses at (x, y), (x+1, y), (x, y+1), (x+1, y+1),
// i.e. box sums with area-weighted sub-pixel edges. The twelve corners are read in pairs of
// adjacent entries (see corner4 below) and blended in 4-lane vectors. Caller guarantees
// haarInside at (x, y) and at (x+1, y+1).
inline void haarBilinear(const Integral& I, int x, int y, int h, float gx, float gy, float* dx,
                         float* dy) {
  const std::uint32_t* p = I.ptr();
  const std::size_t st = I.stride;
  const std::uint32_t* r0 = p + static_cast<std::size_t>(y - h) * st;
  const std::uint32_t* r1 = p + static_cast<std::size_t>(y) * st;
  const std::uint32_t* r2 = r1 + st;
  const std::uint32_t* r3 = p + static_cast<std::size_t>(y + h + 1) * st;
  const int x0 = x - h, x1 = x, x2 = x + 1, x3 = x + h + 1;
  const u32x4 A0 = corner4(r0, r0 + st, x0), A1 = corner4(r0, r0 + st, x1),
              A2 = corner4(r0, r0 + st, x2), A3 = corner4(r0, r0 + st, x3);
  const u32x4 D0 = corner4(r3, r3 + st, x0), D1 = corner4(r3, r3 + st, x1),
              D2 = corner4(r3, r3 + st, x2), D3 = corner4(r3, r3 + st, x3);
  const u32x4 B0 = corner4(r1, r2, x0), B3 = corner4(r1, r2, x3);
  const u32x4 C0 = corner4(r2, r2 + st, x0), C3 = corner4(r2, r2 + st, x3);
  const u32x4 right = D3 - A3 - D2 + A2, left = D1 - A1 - D0 + A0;
  const u32x4 bottom = D3 - C3 - D0 + C0, top = B3 - A3 - B0 + A0;
  const f32x4 fx = __builtin_convertvector(reinterpret_cast<i32x4>(right - left), f32x4);
  const f32x4 fy = __builtin_convertvector(reinterpret_cast<i32x4>(bottom - top), f32x4);
  const f32x4 w = {(1 - gx) * (1 - gy), gx * (1 - gy), (1 - gx) * gy, gx * gy};
  const f32x4 px = fx * w, py = fy * w;
  *dx = (px[0] + px[1]) + (px[2] + px[3]);
  *dy = (py[0] + py[1]) + (py[2] + py[3]);
}

// Degrees in [0, 360). Haar wavelets of side 2h ≈ 4s at the 113 points of the radius-6 grid
// (spacing s), read at their exact sub-pixel positions, one row of samples at a time, Gaussian
// weighted: vectors v_i = r_i·e^{iθ_i}. The orientation window is a raised cosine over the
// whole circle, K(θ − φ) = (1 + cos(θ − φ))/2, instead of Bay's hard π/3 sector: the window
// sum S(φ) = Σ v_i K(θ_i − φ) = A/2 + (R·e^{iφ} + B·e^{−iφ})/4 with A = Σ v_i, R = Σ r_i and
// B = Σ r_i e^{2iθ_i} is exact in closed form (no angle bins, no arctangent per sample), and
// continuous in the data, so a small change of the image no longer moves samples across a
// sector edge. The angle is that of S(φ) at the φ (72 steps of 5°) where |S| is largest.
// Measured on the rotation protocol at 45° (docs/features.md): samples more than 15° off fell
// from 18 % to 12 % (aloeL) and from 25 % to 14 % (baboon) against the π/3 sector.
float orientationDeg(const Integral& I, float x, float y, float s) {
  const OriTable& t = oriTable();
  const int h = std::max(1, cvRound(2.0f * s));
  const float R = 6.0f * s + static_cast<float>(h) + 2.0f;
  const bool inside = x - R >= 0.0f && y - R >= 0.0f && x + R <= static_cast<float>(I.width) &&
                      y + R <= static_cast<float>(I.height);
  float ax = 0.0f, ay = 0.0f, bx = 0.0f, by = 0.0f, r0 = 0.0f;
  int k = 0;
  for (int a = -6; a <= 6; ++a) {
    const int jm = t.halfWidth[static_cast<std::size_t>(a + 6)];
    const SubpixelRows rows = subpixelRows(I, y + static_cast<float>(a) * s, h);
    if (!inside && (rows.iv - h < 0 || rows.iv + h + 1 > I.height)) {
      k += 2 * jm + 1;
      continue;
    }
    for (int b = -jm; b <= jm; ++b, ++k) {
      const float cx = x + static_cast<float>(b) * s;
      if (!inside) {
        const int iu = cvFloor(cx + 0.5f);
        if (iu - h < 0 || iu + h + 1 > I.width) continue;
      }
      float dx, dy;
      haarSubpixel(rows, cx, h, &dx, &dy);
      const float r2 = dx * dx + dy * dy;
      if (r2 == 0.0f) continue;
      const float w = t.w[static_cast<std::size_t>(k)];
      const float r = std::sqrt(r2);
      const float wr = w / r;
      ax += w * dx;
      ay += w * dy;
      bx += wr * (dx * dx - dy * dy);
      by += wr * (2.0f * dx * dy);
      r0 += w * r;
    }
  }
  const CircleTable& c = circleTable();
  double best = -1.0, bestX = 0.0, bestY = 0.0;
  for (int q = 0; q < 72; ++q) {
    const double co = c.cos[q], si = c.sin[q];
    const double sx = 0.5 * ax + 0.25 * (r0 * co + bx * co + by * si);
    const double sy = 0.5 * ay + 0.25 * (r0 * si + by * co - bx * si);
    const double n2 = sx * sx + sy * sy;
    if (n2 > best) {
      best = n2;
      bestX = sx;
      bestY = sy;
    }
  }
  if (!(best > 0.0)) return 0.0f;
  float deg = static_cast<float>(std::atan2(bestY, bestX) * (180.0 / 3.14159265358979323846));
  if (deg < 0.0f) deg += 360.0f;
  if (deg >= 360.0f) deg -= 360.0f;
  return deg;
}

// ---------------------------------------------------------------- descriptor

struct DescTable {
  float w[20][20];
  DescTable() {
    const float sigma = 3.3f;  // in units of s
    for (int k = 0; k < 20; ++k)
      for (int l = 0; l < 20; ++l) {
        const float u = static_cast<float>(l) - 9.5f, v = static_cast<float>(k) - 9.5f;
        w[k][l] = std::exp(-(u * u + v * v) / (2.0f * sigma * sigma));
      }
  }
};
const DescTable& descTable() {
  static const DescTable t;
  return t;
}

// Fills the 20x20 weighted responses in the keypoint's frame.
void sampleResponses(const Integral& I, float x, float y, float s, float angDeg, bool upright,
                     float du[400], float dv[400]) {
  const DescTable& t = descTable();
  const int h = std::max(1, cvRound(s));
  if (upright) {
    int px[20], py[20];
    bool okx[20], oky[20];
    for (int k = 0; k < 20; ++k) {
      const float off = (static_cast<float>(k) - 9.5f) * s;
      px[k] = cvRound(x + off);
      py[k] = cvRound(y + off);
      okx[k] = px[k] - h >= 0 && px[k] + h + 1 <= I.width;
      oky[k] = py[k] - h >= 0 && py[k] + h + 1 <= I.height;
    }
    for (int k = 0; k < 20; ++k)
      for (int l = 0; l < 20; ++l) {
        float* a = du + k * 20 + l;
        float* b = dv + k * 20 + l;
        if (!oky[k] || !okx[l]) {
          *a = *b = 0.0f;
          continue;
        }
        int dx, dy;
        haar(I, px[l], py[k], h, &dx, &dy);
        *a = t.w[k][l] * static_cast<float>(dx);
        *b = t.w[k][l] * static_cast<float>(dy);
      }
    return;
  }
  const float ang = angDeg * (kPi / 180.0f);
  const float co = std::cos(ang), si = std::sin(ang);
  const float R = 9.5f * 1.41421356f * s + 1.0f + static_cast<float>(h) + 1.0f;
  const bool inside = x - R >= 0.0f && y - R >= 0.0f && x + R <= static_cast<float>(I.width) &&
                      y + R <= static_cast<float>(I.height);
  for (int k = 0; k < 20; ++k) {
    const float v = (static_cast<float>(k) - 9.5f) * s;
    const float rx = x - v * si, ry = y + v * co;  // start of the sample row
    for (int l = 0; l < 20; ++l) {
      const float u = (static_cast<float>(l) - 9.5f) * s;
      const float qx = rx + u * co, qy = ry + u * si;
      const int px = cvFloor(qx), py = cvFloor(qy);
      float* a = du + k * 20 + l;
      float* b = dv + k * 20 + l;
      if (!inside && !(haarInside(I, px, py, h) && haarInside(I, px + 1, py + 1, h))) {
        *a = *b = 0.0f;
        continue;
      }
      float fx, fy;
      haarBilinear(I, px, py, h, qx - static_cast<float>(px), qy - static_cast<float>(py), &fx,
                   &fy);
      const float w = t.w[k][l];
      *a = w * (fx * co + fy * si);
      *b = w * (fy * co - fx * si);
    }
  }
}

void computeDescriptor(const Integral& I, float x, float y, float s, float angDeg, bool upright,
                       bool extended, float* out) {
  float du[400], dv[400];
  sampleResponses(I, x, y, s, angDeg, upright, du, dv);
  const int per = extended ? 8 : 4;
  // One subregion (5x5 samples) at a time, summed in registers.
  for (int sr = 0; sr < 4; ++sr)
    for (int sc = 0; sc < 4; ++sc) {
      float* o = out + (sr * 4 + sc) * per;
      if (!extended) {
        float s0 = 0, s1 = 0, s2 = 0, s3 = 0;
        for (int k = 5 * sr; k < 5 * sr + 5; ++k)
          for (int l = 5 * sc; l < 5 * sc + 5; ++l) {
            const float a = du[k * 20 + l], b = dv[k * 20 + l];
            s0 += a;
            s1 += b;
            s2 += std::fabs(a);
            s3 += std::fabs(b);
          }
        o[0] = s0;
        o[1] = s1;
        o[2] = s2;
        o[3] = s3;
      } else {
        float e[8] = {};
        for (int k = 5 * sr; k < 5 * sr + 5; ++k)
          for (int l = 5 * sc; l < 5 * sc + 5; ++l) {
            const float a = du[k * 20 + l], b = dv[k * 20 + l];
            const int i = b >= 0.0f ? 0 : 2;  // dx sums split by the sign of dy
            e[i] += a;
            e[i + 1] += std::fabs(a);
            const int j = a >= 0.0f ? 4 : 6;  // dy sums split by the sign of dx
            e[j] += b;
            e[j + 1] += std::fabs(b);
          }
        std::copy(e, e + 8, o);
      }
    }
  double n2 = 0.0;
  for (int i = 0; i < 16 * per; ++i) n2 += static_cast<double>(out[i]) * out[i];
  if (n2 > 0.0 && std::isfinite(n2)) {
    const float inv = static_cast<float>(1.0 / std::sqrt(n2));
    for (int i = 0; i < 16 * per; ++i) out[i] *= inv;
  } else {
    std::fill(out, out + 16 * per, 0.0f);
  }
}

// Orientation (unless upright) and, when `desc` is non-null, descriptors, in parallel.
void describeKeypoints(const Integral& I, const SurfOptions& o, std::vector<cv::KeyPoint>* kps,
                       cv::Mat* desc) {
  const int n = static_cast<int>(kps->size());
  const int dim = o.surf_extended ? 128 : 64;
  if (desc) desc->create(n, dim, CV_32F);
  // Visit the keypoints top to bottom (the output order is unchanged): neighbours share rows
  // of the integral image, which then stay in cache.
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const cv::Point2f& p = (*kps)[static_cast<std::size_t>(a)].pt;
    const cv::Point2f& q = (*kps)[static_cast<std::size_t>(b)].pt;
    return p.y != q.y ? p.y < q.y : (p.x != q.x ? p.x < q.x : a < b);
  });
  constexpr int kChunk = 16;
  const int tasks = (n + kChunk - 1) / kChunk;
  cv::parallel_for_(cv::Range(0, tasks), [&](const cv::Range& rg) {
    for (int t = rg.start; t < rg.end; ++t) {
      for (int j = t * kChunk; j < std::min(n, (t + 1) * kChunk); ++j) {
        const int i = order[static_cast<std::size_t>(j)];
        cv::KeyPoint& kp = (*kps)[static_cast<std::size_t>(i)];
        const float s = 1.2f * kp.size / 9.0f;
        kp.angle = o.surf_upright ? 0.0f : orientationDeg(I, kp.pt.x, kp.pt.y, s);
        if (desc)
          computeDescriptor(I, kp.pt.x, kp.pt.y, s, kp.angle, o.surf_upright, o.surf_extended,
                            desc->ptr<float>(i));
      }
    }
  });
}

// The calling thread's integral image, kept between calls so that a video's frames reuse one
// buffer; released after the call when it is large (above 64 MB). While a call holds it, a
// nested call on the same thread (TBB may run another task on a thread that waits inside
// parallel_for_) gets a buffer of its own.
class ScopedIntegral {
 public:
  ScopedIntegral() {
    Cache& c = cache();
    if (!c.busy) {
      c.busy = true;
      p_ = &c.integral;
      cached_ = true;
    } else {
      p_ = &own_;
    }
  }
  ~ScopedIntegral() {
    if (!cached_) return;
    if (p_->data.capacity() * sizeof(std::uint32_t) > (std::size_t{64} << 20))
      std::vector<std::uint32_t>().swap(p_->data);
    cache().busy = false;
  }
  ScopedIntegral(const ScopedIntegral&) = delete;
  ScopedIntegral& operator=(const ScopedIntegral&) = delete;
  Integral& get() { return *p_; }

 private:
  struct Cache {
    Integral integral;
    bool busy = false;
  };
  static Cache& cache() {
    thread_local Cache c;
    return c;
  }
  Integral own_;
  Integral* p_ = nullptr;
  bool cached_ = false;
};

}  // namespace

// ---------------------------------------------------------------- SurfExtractor

SurfExtractor::SurfExtractor(const SurfOptions& o) : opt_(o) {
  std::string why;
  if (!opt_.IsValid(&why)) throw Error("SURF options: " + why);
}

FeatureSet SurfExtractor::run(const cv::Mat& image, const cv::Mat& mask, bool describe) const {
  const auto t0 = Clock::now();
  FeatureSet f;
  f.extractor = name();
  f.normType = cv::NORM_L2;
  const cv::Mat gray = toGray8(image);
  f.imageSize = gray.size();
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != gray.size()))
    throw Error("SURF: the mask must be CV_8UC1 and of the image's size (" +
                std::to_string(gray.cols) + "x" + std::to_string(gray.rows) + ")");
  ScopedIntegral integral;
  Integral& I = integral.get();
  surf_detail::computeIntegral(gray, &I);
  f.keypoints = detectKeypoints(I, opt_, mask);
  f.timing.detect_ms = msSince(t0);
  const auto t1 = Clock::now();
  cv::Mat desc;
  describeKeypoints(I, opt_, &f.keypoints, describe ? &desc : nullptr);
  f.descriptors = describe ? desc : cv::Mat();
  f.timing.describe_ms = msSince(t1);
  f.timing.total_ms = msSince(t0);
  return f;
}

FeatureSet SurfExtractor::extract(const cv::Mat& image, const cv::Mat& mask) const {
  return run(image, mask, true);
}

FeatureSet SurfExtractor::detect(const cv::Mat& image, const cv::Mat& mask) const {
  return run(image, mask, false);
}

FeatureSet SurfExtractor::describe(const cv::Mat& image,
                                   const std::vector<cv::KeyPoint>& keypoints) const {
  const auto t0 = Clock::now();
  FeatureSet f;
  f.extractor = name();
  f.normType = cv::NORM_L2;
  const cv::Mat gray = toGray8(image);
  f.imageSize = gray.size();
  ScopedIntegral integral;
  Integral& I = integral.get();
  surf_detail::computeIntegral(gray, &I);
  f.keypoints.reserve(keypoints.size());
  for (const cv::KeyPoint& kp : keypoints) {
    const bool ok = std::isfinite(kp.pt.x) && std::isfinite(kp.pt.y) && kp.pt.x >= 0.0f &&
                    kp.pt.y >= 0.0f && kp.pt.x <= static_cast<float>(gray.cols - 1) &&
                    kp.pt.y <= static_cast<float>(gray.rows - 1) && kp.size > 0.0f &&
                    kp.size <= kMaxDescribeSize;
    if (ok) f.keypoints.push_back(kp);
  }
  f.timing.detect_ms = msSince(t0);
  const auto t1 = Clock::now();
  describeKeypoints(I, opt_, &f.keypoints, &f.descriptors);
  f.timing.describe_ms = msSince(t1);
  f.timing.total_ms = msSince(t0);
  return f;
}

}  // namespace monoscope
