// SURF internals shared by surf.cpp, surf_detect.cpp, surf_describe.cpp and surf_hessian.cpp
// (not part of the public API).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace monoscope {
struct SurfOptions;
}

namespace monoscope::surf_detail {

// Integral image of an 8-bit image, (height+1) x (width+1), entry (y, x) = sum of the pixels
// [0, x) x [0, y). Stored as uint32 with wrap-around: a box sum computed as A − B − C + D in
// modular arithmetic is exact whenever the true sum is below 2^32, i.e. for every box of fewer
// than 2^32/255 ≈ 16.8 M pixels, whatever the image size. The buffer has kPad spare elements
// after the last row so that vector loads of the last row may read (and discard) a few lanes.
struct Integral {
  static constexpr std::size_t kPad = 64;
  std::vector<std::uint32_t> data;
  int width = 0;   // of the image
  int height = 0;
  std::size_t stride = 0;  // width + 1

  const std::uint32_t* ptr() const { return data.data(); }
  std::uint32_t at(int y, int x) const { return data[static_cast<std::size_t>(y) * stride + x]; }
  // Sum over the pixels [x0, x1) x [y0, y1); requires 0 <= x0 <= x1 <= width, same for y.
  std::int32_t box(int x0, int y0, int x1, int y1) const {
    const std::uint32_t s = at(y1, x1) - at(y0, x1) - at(y1, x0) + at(y0, x0);
    return static_cast<std::int32_t>(s);
  }
};

void computeIntegral(const cv::Mat& gray8, Integral* out);

// One box-filter layer: side L = 3·lobe, lobe odd.
struct LayerGeom {
  int L = 9;
  int lobe = 3;
  float invArea = 1.0f / 81.0f;
  int half() const { return (L - 1) / 2; }
};

// det of the box-filter Hessian at the pixels x = (c0 + j)·step, j = 0..n−1, of pixel row y,
// written to out[j]. Every filter must fit: y − half >= 0, y + half + 1 <= height, likewise
// for x. Vectorised (8 lanes; AVX2 when the CPU has it, chosen at run time).
void hessianRow(const Integral& I, const LayerGeom& g, int y, int step, int c0, int n,
                float* out);

// Dxx + Dyy at one pixel (for the sign of the Laplacian); same preconditions.
float hessianTrace(const Integral& I, const LayerGeom& g, int x, int y);
// det at one pixel (reference for tests of the vectorised path).
float hessianDetScalar(const Integral& I, const LayerGeom& g, int x, int y);

// Fast-Hessian keypoints of the image behind I (non-empty mask: CV_8UC1, nonzero = allowed),
// strongest first, at most surf_max_keypoints (surf_detect.cpp).
std::vector<cv::KeyPoint> detectKeypoints(const Integral& I, const SurfOptions& o,
                                          const cv::Mat& mask);
// Orientation (unless upright) and, when `desc` is non-null, descriptors, in parallel
// (surf_describe.cpp).
void describeKeypoints(const Integral& I, const SurfOptions& o, std::vector<cv::KeyPoint>* kps,
                       cv::Mat* desc);

}  // namespace monoscope::surf_detail
