// The simulated world: textures, walls and the wall landmarks (simulator.h).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <utility>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "monoscope/error.h"
#include "monoscope/simulator.h"
#include "sim_internal.h"

namespace monoscope {

namespace fs = std::filesystem;
using sim_detail::kPhotos;

namespace {

std::vector<cv::Mat> pyramid(const cv::Mat& grey) {
  std::vector<cv::Mat> p{grey};
  while (p.back().cols > 16 && p.back().rows > 16) {
    cv::Mat d;
    cv::pyrDown(p.back(), d);
    p.push_back(d);
  }
  return p;
}

// A corner-rich grey texture: smooth value noise, then seeded rectangles, discs and bars.
cv::Mat proceduralTexture(Rng rng, int w, int h) {
  cv::Mat small(h / 32 + 2, w / 32 + 2, CV_32F);
  for (int y = 0; y < small.rows; ++y)
    for (int x = 0; x < small.cols; ++x) small.at<float>(y, x) = static_cast<float>(rng.uniform(60, 190));
  cv::Mat base;
  cv::resize(small, base, cv::Size(w, h), 0, 0, cv::INTER_CUBIC);
  cv::Mat img;
  base.convertTo(img, CV_8U);
  for (int i = 0; i < 220; ++i) {
    const int x = static_cast<int>(rng.below(static_cast<std::uint64_t>(w)));
    const int y = static_cast<int>(rng.below(static_cast<std::uint64_t>(h)));
    const int s = 6 + static_cast<int>(rng.below(40));
    const cv::Scalar c(static_cast<double>(rng.below(256)));
    switch (rng.below(3)) {
      case 0:
        cv::rectangle(img, cv::Rect(x, y, s, 6 + static_cast<int>(rng.below(40))), c, cv::FILLED);
        break;
      case 1:
        cv::circle(img, cv::Point(x, y), s / 2, c, cv::FILLED, cv::LINE_AA);
        break;
      default:
        cv::line(img, cv::Point(x, y), cv::Point(x + s, y + static_cast<int>(rng.below(30))), c, 3,
                 cv::LINE_AA);
    }
  }
  return img;
}

void addBox(std::vector<Wall>& w, double x0, double y0, double x1, double y1, double h) {
  const Eigen::Vector2d p[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  for (int i = 0; i < 4; ++i) {
    Wall wall;
    wall.a = p[i];
    wall.b = p[(i + 1) % 4];
    wall.height_m = h;
    w.push_back(wall);
  }
}

}  // namespace

SimWorld makeWorld(const SimulatorOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  SimWorld w;
  for (const char* name : kPhotos) {
    const std::string p = (fs::path(o.texture_dir) / name).string();
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) continue;
    cv::Mat g = cv::imread(p, cv::IMREAD_GRAYSCALE);
    if (g.empty() || g.cols < 64 || g.rows < 64) continue;
    if (g.cols > 1024) {
      cv::Mat r;
      cv::resize(g, r, cv::Size(1024, g.rows * 1024 / g.cols), 0, 0, cv::INTER_AREA);
      g = r;
    }
    w.textures.push_back(pyramid(g));
    w.texture_names.push_back(name);
  }
  if (w.textures.empty()) {
    if (!o.allow_procedural_textures)
      throw Error(o.texture_dir + ": no photographs for the simulator's textures (install "
                                  "Debian's opencv-doc, or allow procedural textures)");
    Rng trng = Rng(o.seed).split(0x7e47);
    for (int i = 0; i < 8; ++i) {
      w.textures.push_back(pyramid(proceduralTexture(trng.split(static_cast<std::uint64_t>(i)), 768, 576)));
      w.texture_names.push_back("procedural-" + std::to_string(i));
    }
    w.texture_source = "procedural";
  } else {
    w.texture_source = "photographs (" + o.texture_dir + ")";
  }

  const double H = o.sim_wall_height_m;
  if (o.sim_trajectory == "corridor") {
    addBox(w.walls, -12.0, -1.3, 12.0, 1.3, H);
  } else {
    addBox(w.walls, -5.0, -3.5, 5.0, 3.5, H);
    if (o.sim_trajectory == "loop") {
      addBox(w.walls, -0.7, -0.7, 0.7, 0.7, H);
    } else {
      addBox(w.walls, -2.4, -0.3, -1.8, 0.3, H);
      addBox(w.walls, 1.8, -0.3, 2.4, 0.3, H);
    }
  }
  // Long walls are split into 3 m panels, each with its own photograph (fewer repeats).
  std::vector<Wall> panels;
  for (const Wall& wall : w.walls) {
    const double len = (wall.b - wall.a).norm();
    const int n = std::max(1, static_cast<int>(std::round(len / 3.0)));
    for (int i = 0; i < n; ++i) {
      Wall p = wall;
      p.a = wall.a + (wall.b - wall.a) * (static_cast<double>(i) / n);
      p.b = wall.a + (wall.b - wall.a) * (static_cast<double>(i + 1) / n);
      panels.push_back(p);
    }
  }
  w.walls = panels;
  // Textures: a seeded permutation, so neighbouring panels differ.
  Rng rng = Rng(o.seed).split(0x3a11);
  const int nt = static_cast<int>(w.textures.size());
  std::vector<int> order(static_cast<std::size_t>(nt));
  for (int i = 0; i < nt; ++i) order[static_cast<std::size_t>(i)] = i;
  for (int i = nt - 1; i > 0; --i)
    std::swap(order[static_cast<std::size_t>(i)],
              order[rng.below(static_cast<std::uint64_t>(i + 1))]);
  const int floorTex = order.back();
  for (std::size_t i = 0; i < w.walls.size(); ++i) {
    Wall& wall = w.walls[i];
    const int wallTextures = nt > 1 ? nt - 1 : 1;
    wall.texture = order[i % static_cast<std::size_t>(wallTextures)];
    const cv::Mat& t = w.textures[static_cast<std::size_t>(wall.texture)][0];
    wall.texel_m = 3.0 / t.cols;
    wall.offset_m = rng.uniform(0.0, 3.0);
  }
  w.floor_textured = o.sim_floor;
  w.floor_texture = floorTex;
  w.floor_texel_m = 3.0 / w.textures[static_cast<std::size_t>(floorTex)][0].cols;
  return w;
}

LandmarkMap makeLandmarks(const SimulatorOptions& o, const SimWorld& w) {
  LandmarkMap map;
  if (o.sim_landmarks == 0) return map;
  struct Cand {
    Eigen::Vector3d p;
    float strength;
  };
  // Corners of each texture, with their Shi-Tomasi strength.
  std::vector<std::vector<std::pair<cv::Point2f, float>>> corners(w.textures.size());
  for (std::size_t t = 0; t < w.textures.size(); ++t) {
    const cv::Mat& img = w.textures[t][0];
    std::vector<cv::Point2f> pts;
    cv::goodFeaturesToTrack(img, pts, 400, 0.01, 10.0);
    cv::Mat eig;
    cv::cornerMinEigenVal(img, eig, 3);
    for (const auto& p : pts)
      corners[t].push_back({p, eig.at<float>(cvRound(p.y), cvRound(p.x))});
  }
  std::vector<std::vector<Cand>> perWall(w.walls.size());
  const double margin = 0.02;
  for (std::size_t i = 0; i < w.walls.size(); ++i) {
    const Wall& wall = w.walls[i];
    const cv::Mat& img = w.textures[static_cast<std::size_t>(wall.texture)][0];
    const double len = (wall.b - wall.a).norm();
    const double tw = img.cols * wall.texel_m, th = img.rows * wall.texel_m;
    const int j0 = static_cast<int>(std::floor(wall.offset_m / tw)) - 1;
    const int j1 = static_cast<int>(std::ceil((len + wall.offset_m) / tw)) + 1;
    const int i1 = static_cast<int>(std::ceil(wall.height_m / th));
    for (const auto& [c, strength] : corners[static_cast<std::size_t>(wall.texture)])
      for (int j = j0; j <= j1; ++j)
        for (int r = 0; r <= i1; ++r) {
          // The renderer samples texture (u, v) at pixel-centre coordinates u + 0.5.
          const double s = (c.x + 0.5) * wall.texel_m + j * tw - wall.offset_m;
          const double z = wall.height_m - ((c.y + 0.5) * wall.texel_m + r * th);
          if (s < margin || s > len - margin || z < margin || z > wall.height_m - margin) continue;
          const Eigen::Vector2d xy = wall.a + (wall.b - wall.a) * (s / len);
          perWall[i].push_back({Eigen::Vector3d(xy.x(), xy.y(), z), strength});
        }
    std::stable_sort(perWall[i].begin(), perWall[i].end(),
                     [](const Cand& a, const Cand& b) { return a.strength > b.strength; });
  }
  std::vector<std::size_t> next(w.walls.size(), 0);
  bool any = true;
  while (any && static_cast<int>(map.landmarks.size()) < o.sim_landmarks) {
    any = false;
    for (std::size_t i = 0; i < w.walls.size() &&
                            static_cast<int>(map.landmarks.size()) < o.sim_landmarks;
         ++i) {
      if (next[i] >= perWall[i].size()) continue;
      any = true;
      Landmark l;
      l.id = static_cast<int>(map.landmarks.size());
      l.position = perWall[i][next[i]++].p;
      map.landmarks.push_back(l);
    }
  }
  return map;
}

}  // namespace monoscope
