// SURF's orientation and descriptor: Haar wavelet responses (whole-pixel and sub-pixel), the
// dominant orientation and the 64- or 128-dimensional descriptor. See features.h for the method
// and the conventions.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include <emmintrin.h>

#include <opencv2/core.hpp>

#include "features/surf_internal.h"
#include "monoscope/features.h"

namespace monoscope::surf_detail {

namespace {

constexpr float kPi = 3.14159265358979323846f;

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

}  // namespace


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

}  // namespace monoscope::surf_detail
