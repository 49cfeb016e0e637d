// The simulator's renderer: ray casting every pixel of a frame, with image noise (simulator.h).
#include <algorithm>
#include <cmath>
#include <limits>

#include "monoscope/simulator.h"
#include "sim_internal.h"

namespace monoscope {

SimRenderer::SimRenderer(const SimWorld& world, const PinholeCamera& cam, const CameraMount& mount)
    : world_(world), cam_(cam), mount_(mount) {
  rays_.resize(static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height));
  if (!cam.hasDistortion()) {
    // Separable: the ray of (u, v) is ((u - cx)/fx, (v - cy)/fy, 1), normalised.
    for (int v = 0; v < cam.height; ++v) {
      const double y = (v - cam.cy) / cam.fy;
      for (int u = 0; u < cam.width; ++u) {
        const Eigen::Vector3d r = Eigen::Vector3d((u - cam.cx) / cam.fx, y, 1.0).normalized();
        rays_[static_cast<std::size_t>(v) * static_cast<std::size_t>(cam.width) +
              static_cast<std::size_t>(u)] = r.cast<float>();
      }
    }
  } else {
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u)
        rays_[static_cast<std::size_t>(v) * static_cast<std::size_t>(cam.width) +
              static_cast<std::size_t>(u)] = cam.unproject(Eigen::Vector2d(u, v)).cast<float>();
  }
  // When every ray points ahead of the camera's vertical plane (a view under 180 degrees and a
  // moderate pitch), walls wholly behind that plane cannot be hit and are skipped per frame.
  const Eigen::Matrix3d Rt = mount.worldToCameraRotation(0.0).transpose();
  const Eigen::Vector2d fwd(-std::sin(mount.yaw_rad), std::cos(mount.yaw_rad));
  columnCoherent_ = !cam.hasDistortion() && mount.pitch_rad == 0.0 && !world.walls.empty();
  for (const Wall& w : world.walls)
    if (w.height_m != world.walls.front().height_m || w.height_m <= mount.height_m)
      columnCoherent_ = false;
  cullBehind_ = true;
  for (const auto& r : rays_) {
    const Eigen::Vector3d d = Rt * r.cast<double>();
    if (d.x() * fwd.x() + d.y() * fwd.y() <= 1e-6) {
      cullBehind_ = false;
      break;
    }
  }
}

namespace {

inline int wrapIndex(long i, int n) {
  long r = i % n;
  return static_cast<int>(r < 0 ? r + n : r);
}

// Bilinear sample of a tiled texture at continuous pixel coordinates (pixel centres at +0.5).
inline float sampleTiled(const cv::Mat& t, double u, double v) {
  u -= 0.5;
  v -= 0.5;
  const double fu = std::floor(u), fv = std::floor(v);
  const float a = static_cast<float>(u - fu), b = static_cast<float>(v - fv);
  const int x0 = wrapIndex(static_cast<long>(fu), t.cols), y0 = wrapIndex(static_cast<long>(fv), t.rows);
  const int x1 = x0 + 1 == t.cols ? 0 : x0 + 1, y1 = y0 + 1 == t.rows ? 0 : y0 + 1;
  const std::uint8_t* r0 = t.ptr<std::uint8_t>(y0);
  const std::uint8_t* r1 = t.ptr<std::uint8_t>(y1);
  const float top = r0[x0] + a * (static_cast<float>(r0[x1]) - r0[x0]);
  const float bot = r1[x0] + a * (static_cast<float>(r1[x1]) - r1[x0]);
  return top + b * (bot - top);
}

// The nearest mip level: level l when the footprint is within a factor sqrt 2 of 2^l texels.
inline int mipLevel(double footprint_m, double texel_m, int levels) {
  double ratio = footprint_m / texel_m;
  int l = 0;
  while (ratio > 1.4142135623730951 && l + 1 < levels) {
    ratio *= 0.5;
    ++l;
  }
  return l;
}

}  // namespace

double SimRenderer::wallDistance2d(const Eigen::Vector2d& o, const Eigen::Vector2d& d) const {
  double best = std::numeric_limits<double>::infinity();
  for (const Wall& w : world_.walls) best = std::min(best, sim_detail::segmentHit(w, o, d));
  return best;
}

void SimRenderer::renderRows(const Pose2& pose, int y0, int y1, cv::Mat& img) const {
  const Eigen::Matrix3d Rt = mount_.worldToCameraRotation(pose.beta).transpose();
  const Eigen::Vector3d C = mount_.centre(pose);
  const Eigen::Matrix3f R = Rt.cast<float>();
  const double ifx = 1.0 / cam_.fx;
  // Per frame and wall: everything that does not depend on the ray. With the ray's horizontal
  // part (dx, dy), den = dx·ey - dy·ex, the hit distance is lam = nl / den and the position
  // along the wall mu = (ax·dy - ay·dx) / den; the tests below avoid the divisions until a
  // wall is actually the nearest so far.
  struct WallPre {
    float ax, ay, ex, ey, nl, len, h, texel, offset;
    const std::vector<cv::Mat>* tex;
  };
  std::vector<WallPre> walls;
  walls.reserve(world_.walls.size());
  const double fx = -std::sin(pose.beta + mount_.yaw_rad), fy = std::cos(pose.beta + mount_.yaw_rad);
  for (const Wall& w : world_.walls) {
    const double ax = w.a.x() - C.x(), ay = w.a.y() - C.y();
    const double bx = w.b.x() - C.x(), by = w.b.y() - C.y();
    // A wall wholly behind the camera (beyond what any ray of a < 180 deg view can reach).
    if (cullBehind_ && ax * fx + ay * fy < 0.0 && bx * fx + by * fy < 0.0) continue;
    const double ex = bx - ax, ey = by - ay;
    walls.push_back({static_cast<float>(ax), static_cast<float>(ay), static_cast<float>(ex),
                     static_cast<float>(ey), static_cast<float>(ax * ey - ay * ex),
                     static_cast<float>((w.b - w.a).norm()), static_cast<float>(w.height_m),
                     static_cast<float>(w.texel_m), static_cast<float>(w.offset_m),
                     &world_.textures[static_cast<std::size_t>(w.texture)]});
  }
  const auto& floorTex = world_.textures[static_cast<std::size_t>(world_.floor_texture)];
  const int floorLevels = static_cast<int>(floorTex.size());
  const float cz = static_cast<float>(C.z());
  const int W = cam_.width;
  if (columnCoherent_) {
    // A level camera without distortion: the ray of pixel (u, v) is (x_u, y_v, 1) in the camera
    // frame, whose horizontal part x_u·right + forward depends on the column only. So the
    // nearest wall of a column is found once, for every row (all walls have the same height
    // and the camera is below it, so a ray that passes over the nearest wall passes over every
    // wall behind it, and one that passes under it meets the floor first).
    const double hd = pose.beta + mount_.yaw_rad;
    const double rx = std::cos(hd), ry = std::sin(hd), fwx = -std::sin(hd), fwy = std::cos(hd);
    struct Col {
      float dx, dy, lam, mu, den;
      const WallPre* wall;
    };
    std::vector<Col> cols(static_cast<std::size_t>(W));
    for (int u = 0; u < W; ++u) {
      const double xu = (u - cam_.cx) / cam_.fx;
      Col& c = cols[static_cast<std::size_t>(u)];
      c.dx = static_cast<float>(xu * rx + fwx);
      c.dy = static_cast<float>(xu * ry + fwy);
      c.lam = std::numeric_limits<float>::infinity();
      c.wall = nullptr;
      for (const WallPre& w : walls) {
        float den = c.dx * w.ey - c.dy * w.ex;
        float nl = w.nl, mun = w.ax * c.dy - w.ay * c.dx;
        if (den < 0) {
          den = -den;
          nl = -nl;
          mun = -mun;
        }
        if (!(den > 1e-9f) || nl <= 0.0f || mun < 0.0f || mun > den || nl >= c.lam * den) continue;
        c.lam = nl / den;
        c.mu = mun / den;
        c.den = den;
        c.wall = &w;
      }
    }
    for (int v = y0; v < y1; ++v) {
      std::uint8_t* row = img.ptr<std::uint8_t>(v);
      const float y = static_cast<float>((v - cam_.cy) / cam_.fy);  // > 0: below the horizon
      const float lamFloor = y > 0.0f ? cz / y : std::numeric_limits<float>::infinity();
      for (int u = 0; u < W; ++u) {
        const Col& c = cols[static_cast<std::size_t>(u)];
        const float norm = std::sqrt(c.dx * c.dx + c.dy * c.dy + y * y);
        float value;
        if (lamFloor < c.lam) {
          if (world_.floor_textured) {
            const double px = C.x() + lamFloor * c.dx, py = C.y() + lamFloor * c.dy;
            const double fp = lamFloor * norm * ifx / std::sqrt(std::max(0.05f, y / norm));
            const int l = mipLevel(fp, world_.floor_texel_m, floorLevels);
            const double sc = 1.0 / (world_.floor_texel_m * static_cast<double>(1 << l));
            value = sampleTiled(floorTex[static_cast<std::size_t>(l)], px * sc, -py * sc);
          } else {
            value = world_.plain_floor_grey;
          }
        } else if (c.wall && cz - y * c.lam <= c.wall->h) {
          const WallPre* hit = c.wall;
          const float z = cz - y * c.lam;
          const double fp = c.lam * norm * ifx /
                            std::sqrt(std::max(0.05f, c.den / (hit->len * norm)));
          const int l = mipLevel(fp, hit->texel, static_cast<int>(hit->tex->size()));
          const double sc = 1.0 / (static_cast<double>(hit->texel) * static_cast<double>(1 << l));
          value = sampleTiled((*hit->tex)[static_cast<std::size_t>(l)],
                              (static_cast<double>(c.mu) * hit->len + hit->offset) * sc,
                              (static_cast<double>(hit->h) - z) * sc);
        } else {
          value = world_.ceiling_grey;
        }
        row[u] = static_cast<std::uint8_t>(value + 0.5f);
      }
    }
    return;
  }
  for (int v = y0; v < y1; ++v) {
    std::uint8_t* row = img.ptr<std::uint8_t>(v);
    const Eigen::Vector3f* rays = &rays_[static_cast<std::size_t>(v) * static_cast<std::size_t>(W)];
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3f df = R * rays[u];
      const float dx = df.x(), dy = df.y(), dz = df.z();
      float best = std::numeric_limits<float>::infinity();
      const WallPre* hit = nullptr;
      float hitMu = 0, hitZ = 0, hitCos = 1;
      for (const WallPre& w : walls) {
        float den = dx * w.ey - dy * w.ex;
        float nl = w.nl, mun = w.ax * dy - w.ay * dx;
        if (den < 0) {
          den = -den;
          nl = -nl;
          mun = -mun;
        }
        // lam = nl/den in (0, best); mu = mun/den in [0, 1].
        if (!(den > 1e-9f) || nl <= 0.0f || mun < 0.0f || mun > den || nl >= best * den) continue;
        const float lam = nl / den;
        const float z = cz + lam * dz;
        if (z < 0.0f || z > w.h) continue;
        best = lam;
        hit = &w;
        hitMu = mun / den;
        hitZ = z;
        hitCos = den / w.len;
      }
      float value;
      const float lamFloor = dz < 0.0f ? -cz / dz : std::numeric_limits<float>::infinity();
      if (lamFloor < best) {
        if (world_.floor_textured) {
          const double px = C.x() + lamFloor * dx, py = C.y() + lamFloor * dy;
          const double fp = lamFloor * ifx / std::sqrt(std::max(0.05f, -dz));
          const int l = mipLevel(fp, world_.floor_texel_m, floorLevels);
          const double sc = 1.0 / (world_.floor_texel_m * static_cast<double>(1 << l));
          value = sampleTiled(floorTex[static_cast<std::size_t>(l)], px * sc, -py * sc);
        } else {
          value = world_.plain_floor_grey;
        }
      } else if (hit) {
        const double fp = best * ifx / std::sqrt(std::max(0.05f, hitCos));
        const int l = mipLevel(fp, hit->texel, static_cast<int>(hit->tex->size()));
        const double sc = 1.0 / (static_cast<double>(hit->texel) * static_cast<double>(1 << l));
        value = sampleTiled((*hit->tex)[static_cast<std::size_t>(l)],
                            (static_cast<double>(hitMu) * hit->len + hit->offset) * sc,
                            (static_cast<double>(hit->h) - hitZ) * sc);
      } else {
        value = world_.ceiling_grey;
      }
      row[u] = static_cast<std::uint8_t>(value + 0.5f);
    }
  }
}

cv::Mat SimRenderer::render(const Pose2& pose, double noiseSigma, const Rng* noiseBase,
                            std::uint64_t frame) const {
  cv::Mat img(cam_.height, cam_.width, CV_8UC1);
  renderRows(pose, 0, cam_.height, img);
  if (noiseSigma > 0.0 && noiseBase) {
    const Rng frameRng = noiseBase->split(frame);
    for (int v = 0; v < img.rows; ++v) {
      Rng r = frameRng.split(static_cast<std::uint64_t>(v));
      std::uint8_t* row = img.ptr<std::uint8_t>(v);
      // Approximately Gaussian noise of standard deviation sigma: the sum of four 16-bit
      // uniforms of one draw (Irwin-Hall, n = 4), centred and scaled; one draw per pixel.
      const double scale = noiseSigma / (65536.0 * std::sqrt(4.0 / 12.0));
      for (int u = 0; u < img.cols; ++u) {
        const std::uint64_t x = r.nextU64();
        const double sum = static_cast<double>((x & 0xffff) + ((x >> 16) & 0xffff) +
                                               ((x >> 32) & 0xffff) + (x >> 48)) -
                           2.0 * 65535.0;
        row[u] = static_cast<std::uint8_t>(
            std::clamp(std::lround(row[u] + scale * sum), 0L, 255L));
      }
    }
  }
  return img;
}

}  // namespace monoscope
