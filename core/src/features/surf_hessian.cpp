// SURF: integral image and the Fast-Hessian box filters.
//
// The row kernel is written with GCC vector extensions (8 lanes of 32 bits). The same source
// is compiled twice through target_clones: for AVX2 and for the x86-64 baseline (SSE2, where
// each 8-lane operation becomes two 4-lane ones); the loader picks one at run time. Every
// filter of a layer reads the integral image at constant offsets from the output pixel, so the
// inner loop is 32 streams of sequential loads (step 1), or of loads every second element
// (step 2, de-interleaved with a shuffle), with no per-pixel branches.
#include <algorithm>
#include <cstring>

#include "features/surf_internal.h"

namespace monoscope::surf_detail {

void computeIntegral(const cv::Mat& gray8, Integral* out) {
  CV_Assert(gray8.type() == CV_8UC1);
  const int w = gray8.cols, h = gray8.rows;
  out->width = w;
  out->height = h;
  out->stride = static_cast<std::size_t>(w) + 1;
  const std::size_t n = out->stride * (static_cast<std::size_t>(h) + 1) + Integral::kPad;
  if (out->data.size() != n) out->data.resize(n);  // every entry is written below
  std::uint32_t* d = out->data.data();
  std::fill(d, d + out->stride, 0u);
  std::fill(d + n - Integral::kPad, d + n, 0u);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* src = gray8.ptr<std::uint8_t>(y);
    const std::uint32_t* prev = d + static_cast<std::size_t>(y) * out->stride;
    std::uint32_t* cur = d + static_cast<std::size_t>(y + 1) * out->stride;
    std::uint32_t run = 0;
    cur[0] = 0;
    for (int x = 0; x < w; ++x) {
      run += src[x];
      cur[x + 1] = prev[x + 1] + run;  // wraps modulo 2^32 on huge images: see Integral
    }
  }
}

namespace {

#if defined(__GNUC__)
// 32-byte vectors passed between always-inline helpers never cross an ABI boundary.
#pragma GCC diagnostic ignored "-Wpsabi"
typedef std::uint32_t u32x8 __attribute__((vector_size(32)));
typedef std::int32_t i32x8 __attribute__((vector_size(32)));
typedef float f32x8 __attribute__((vector_size(32)));
#define MONOSCOPE_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#error "surf_hessian.cpp needs GCC or Clang vector extensions"
#endif

// The 32 lookups of one pixel's three filters, as offsets from the pixel's integral entry.
struct Offsets {
  // Dxx: rows {r0, r1} x cols {a, b, c, d}; Dyy: cols {c0, c1} x rows {a, b, c, d};
  // Dxy: rows {q0..q3} x cols {p0..p3}. All in elements, relative to (y, x) = entry (y, x).
  std::ptrdiff_t xx[8];
  std::ptrdiff_t yy[8];
  std::ptrdiff_t xy[16];
};

Offsets makeOffsets(const LayerGeom& g, std::ptrdiff_t stride) {
  const int h = g.half(), l = g.lobe, lh = (g.lobe - 1) / 2;
  Offsets o{};
  auto at = [stride](int dy, int dx) { return static_cast<std::ptrdiff_t>(dy) * stride + dx; };
  // Dxx = box(full) − 3·box(middle lobe); height 2l−1, width L.
  const int xr0 = -(l - 1), xr1 = l;
  const int xc[4] = {-h, -lh, lh + 1, h + 1};
  for (int i = 0; i < 4; ++i) {
    o.xx[i] = at(xr0, xc[i]);
    o.xx[4 + i] = at(xr1, xc[i]);
  }
  // Dyy: the transpose.
  const int yc0 = -(l - 1), yc1 = l;
  const int yr[4] = {-h, -lh, lh + 1, h + 1};
  for (int i = 0; i < 4; ++i) {
    o.yy[i] = at(yr[i], yc0);
    o.yy[4 + i] = at(yr[i], yc1);
  }
  // Dxy: four l x l lobes around a one-pixel cross.
  const int e[4] = {-l, 0, 1, l + 1};
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) o.xy[r * 4 + c] = at(e[r], e[c]);
  return o;
}

// Loads 8 integral entries, at p[0], p[s], ..., p[7s].
template <int kStep>
MONOSCOPE_ALWAYS_INLINE u32x8 load8(const std::uint32_t* p, int step) {
  u32x8 v;
  if constexpr (kStep == 1) {
    (void)step;
    std::memcpy(&v, p, sizeof v);
  } else if constexpr (kStep == 2) {
    (void)step;
    u32x8 a, b;
    std::memcpy(&a, p, sizeof a);
    std::memcpy(&b, p + 8, sizeof b);
#if defined(__clang__)  // the fuzz build (tests/fuzz) compiles with clang
    v = __builtin_shufflevector(a, b, 0, 2, 4, 6, 8, 10, 12, 14);
#else
    const u32x8 even = {0, 2, 4, 6, 8, 10, 12, 14};
    v = __builtin_shuffle(a, b, even);
#endif
  } else {
    v = u32x8{p[0],        p[step],     p[2 * step], p[3 * step],
              p[4 * step], p[5 * step], p[6 * step], p[7 * step]};
  }
  return v;
}

template <int kStep>
MONOSCOPE_ALWAYS_INLINE void rowKernel(const std::uint32_t* base, const Offsets& o,
                                       float invArea, int step, int n, float* out) {
  const f32x8 inv = {invArea, invArea, invArea, invArea, invArea, invArea, invArea, invArea};
  const float w2 = 0.81f;  // 0.9², Bay's relative weight of Dxy
  const f32x8 k081 = {w2, w2, w2, w2, w2, w2, w2, w2};
  // n >= 8 (callers guarantee): the last chunk overlaps the previous one instead of a tail.
  for (int j0 = 0; j0 < n; j0 += 8) {
    const int j = std::min(j0, n - 8);
    const std::uint32_t* p = base + static_cast<std::ptrdiff_t>(j) * step;
    const u32x8 a0 = load8<kStep>(p + o.xx[0], step), a1 = load8<kStep>(p + o.xx[1], step);
    const u32x8 a2 = load8<kStep>(p + o.xx[2], step), a3 = load8<kStep>(p + o.xx[3], step);
    const u32x8 b0 = load8<kStep>(p + o.xx[4], step), b1 = load8<kStep>(p + o.xx[5], step);
    const u32x8 b2 = load8<kStep>(p + o.xx[6], step), b3 = load8<kStep>(p + o.xx[7], step);
    const u32x8 full = (b3 - a3) - (b0 - a0);
    const u32x8 mid = (b2 - a2) - (b1 - a1);
    const i32x8 dxx = reinterpret_cast<i32x8>(full - 3u * mid);

    const u32x8 c0 = load8<kStep>(p + o.yy[0], step), c1 = load8<kStep>(p + o.yy[1], step);
    const u32x8 c2 = load8<kStep>(p + o.yy[2], step), c3 = load8<kStep>(p + o.yy[3], step);
    const u32x8 d0 = load8<kStep>(p + o.yy[4], step), d1 = load8<kStep>(p + o.yy[5], step);
    const u32x8 d2 = load8<kStep>(p + o.yy[6], step), d3 = load8<kStep>(p + o.yy[7], step);
    const u32x8 fullY = (d3 - c3) - (d0 - c0);
    const u32x8 midY = (d2 - c2) - (d1 - c1);
    const i32x8 dyy = reinterpret_cast<i32x8>(fullY - 3u * midY);

    u32x8 g[16];
    for (int i = 0; i < 16; ++i) g[i] = load8<kStep>(p + o.xy[i], step);
    const u32x8 tl = g[5] - g[1] - g[4] + g[0];
    const u32x8 tr = g[7] - g[3] - g[6] + g[2];
    const u32x8 bl = g[13] - g[9] - g[12] + g[8];
    const u32x8 br = g[15] - g[11] - g[14] + g[10];
    const i32x8 dxy = reinterpret_cast<i32x8>((tl + br) - (tr + bl));

    const f32x8 fxx = __builtin_convertvector(dxx, f32x8) * inv;
    const f32x8 fyy = __builtin_convertvector(dyy, f32x8) * inv;
    const f32x8 fxy = __builtin_convertvector(dxy, f32x8) * inv;
    const f32x8 det = fxx * fyy - k081 * fxy * fxy;
    std::memcpy(out + j, &det, sizeof det);
  }
}

MONOSCOPE_ALWAYS_INLINE float detAt(const std::uint32_t* p, const Offsets& o, float invArea,
                                    float* trace) {
  const std::uint32_t full = (p[o.xx[7]] - p[o.xx[3]]) - (p[o.xx[4]] - p[o.xx[0]]);
  const std::uint32_t mid = (p[o.xx[6]] - p[o.xx[2]]) - (p[o.xx[5]] - p[o.xx[1]]);
  const std::int32_t dxx = static_cast<std::int32_t>(full - 3u * mid);
  const std::uint32_t fullY = (p[o.yy[7]] - p[o.yy[3]]) - (p[o.yy[4]] - p[o.yy[0]]);
  const std::uint32_t midY = (p[o.yy[6]] - p[o.yy[2]]) - (p[o.yy[5]] - p[o.yy[1]]);
  const std::int32_t dyy = static_cast<std::int32_t>(fullY - 3u * midY);
  auto G = [&](int i) { return p[o.xy[i]]; };
  const std::uint32_t tl = G(5) - G(1) - G(4) + G(0);
  const std::uint32_t tr = G(7) - G(3) - G(6) + G(2);
  const std::uint32_t bl = G(13) - G(9) - G(12) + G(8);
  const std::uint32_t br = G(15) - G(11) - G(14) + G(10);
  const std::int32_t dxy = static_cast<std::int32_t>((tl + br) - (tr + bl));
  const float fxx = static_cast<float>(dxx) * invArea;
  const float fyy = static_cast<float>(dyy) * invArea;
  const float fxy = static_cast<float>(dxy) * invArea;
  if (trace) *trace = fxx + fyy;
  return fxx * fyy - 0.81f * fxy * fxy;
}

__attribute__((target_clones("avx2", "default"))) void hessianRowImpl(
    const std::uint32_t* base, const Offsets* o, float invArea, int step, int n, float* out) {
  if (step == 1)
    rowKernel<1>(base, *o, invArea, step, n, out);
  else if (step == 2)
    rowKernel<2>(base, *o, invArea, step, n, out);
  else
    rowKernel<0>(base, *o, invArea, step, n, out);
}

}  // namespace

void hessianRow(const Integral& I, const LayerGeom& g, int y, int step, int c0, int n,
                float* out) {
  if (n <= 0) return;
  const Offsets o = makeOffsets(g, static_cast<std::ptrdiff_t>(I.stride));
  const std::uint32_t* base =
      I.ptr() + static_cast<std::size_t>(y) * I.stride + static_cast<std::size_t>(c0) * step;
  if (n < 8) {
    for (int j = 0; j < n; ++j)
      out[j] = detAt(base + static_cast<std::ptrdiff_t>(j) * step, o, g.invArea, nullptr);
    return;
  }
  hessianRowImpl(base, &o, g.invArea, step, n, out);
}

float hessianTrace(const Integral& I, const LayerGeom& g, int x, int y) {
  const Offsets o = makeOffsets(g, static_cast<std::ptrdiff_t>(I.stride));
  float tr = 0.0f;
  detAt(I.ptr() + static_cast<std::size_t>(y) * I.stride + x, o, g.invArea, &tr);
  return tr;
}

float hessianDetScalar(const Integral& I, const LayerGeom& g, int x, int y) {
  const Offsets o = makeOffsets(g, static_cast<std::ptrdiff_t>(I.stride));
  return detAt(I.ptr() + static_cast<std::size_t>(y) * I.stride + x, o, g.invArea, nullptr);
}

}  // namespace monoscope::surf_detail
