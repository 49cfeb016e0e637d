#include "monoscope/simulator.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "monoscope/atomic_file.h"
#include "monoscope/error.h"

namespace monoscope {

namespace fs = std::filesystem;

// ---------------------------------------------------------------- options

ParamModule SimulatorOptions::paramModule() {
  return {"simulator", "Simulator", MONOSCOPE_PARAM_DEFS(MONOSCOPE_SIMULATOR_PARAMS, "simulator"),
          {}};
}

SimulatorOptions SimulatorOptions::fromParams(const ParamSet& p_) {
  SimulatorOptions o_;
  MONOSCOPE_READ_PARAMS(MONOSCOPE_SIMULATOR_PARAMS)
  o_.motion = MotionOptions::fromParams(p_);
  o_.surf = SurfOptions::fromParams(p_);
  o_.seed = p_.seed();
  return o_;
}

bool SimulatorOptions::IsValid(std::string* why_) const {
  const SimulatorOptions& o_ = *this;
  MONOSCOPE_VALIDATE_FIELDS(MONOSCOPE_SIMULATOR_PARAMS)
  if (!motion.IsValid(why_)) return false;
  if (!surf.IsValid(why_)) return false;
  if (sim_kidnap_frame >= sim_frames) {
    if (why_)
      *why_ = "parameter 'sim_kidnap_frame' = " + std::to_string(sim_kidnap_frame) +
              ": must be below sim_frames (" + std::to_string(sim_frames) + "), or -1 for none";
    return false;
  }
  if (sim_surf_map && sim_bearings) {
    if (why_)
      *why_ = "parameter 'sim_surf_map' = true: needs sim_bearings = false (landmarks.txt then "
              "holds the SURF map, and bearings.txt would refer to the texture corners' ids)";
    return false;
  }
  if (sim_camera_height_m >= sim_wall_height_m) {
    if (why_)
      *why_ = "parameter 'sim_camera_height_m' = " + std::to_string(sim_camera_height_m) +
              ": must be below sim_wall_height_m (" + std::to_string(sim_wall_height_m) + ")";
    return false;
  }
  return true;
}

std::string SimulatorOptions::canonical() const {
  std::ostringstream s;
  s.precision(17);
  const SimulatorOptions& o_ = *this;
#define MONOSCOPE_C_REAL_(n, d, lo, hi, u, h) s << #n << "=" << o_.n << "\n";
#define MONOSCOPE_C_INT_(n, d, lo, hi, u, h) s << #n << "=" << o_.n << "\n";
#define MONOSCOPE_C_BOOL_(n, d, h) s << #n << "=" << (o_.n ? 1 : 0) << "\n";
#define MONOSCOPE_C_CHOICE_(n, d, c, h) s << #n << "=" << o_.n << "\n";
  MONOSCOPE_SIMULATOR_PARAMS(MONOSCOPE_C_REAL_, MONOSCOPE_C_INT_, MONOSCOPE_C_BOOL_,
                             MONOSCOPE_C_CHOICE_)
#undef MONOSCOPE_C_REAL_
#undef MONOSCOPE_C_INT_
#undef MONOSCOPE_C_BOOL_
#undef MONOSCOPE_C_CHOICE_
  s << "motion_model=" << motion.motion_model << "\nalpha_for=" << motion.alpha_for
    << "\nalpha_side=" << motion.alpha_side << "\nalpha_rot=" << motion.alpha_rot
    << "\nalpha_rot_for=" << motion.alpha_rot_for << "\nrfr_alpha1=" << motion.rfr_alpha1
    << "\nrfr_alpha2=" << motion.rfr_alpha2 << "\nrfr_alpha3=" << motion.rfr_alpha3
    << "\nrfr_alpha4=" << motion.rfr_alpha4 << "\nseed=" << seed
    << "\ntexture_dir=" << texture_dir
    << "\nallow_procedural_textures=" << (allow_procedural_textures ? 1 : 0) << "\n";
  if (sim_surf_map)
    s << "surf_hessian_threshold=" << surf.surf_hessian_threshold
      << "\nsurf_octaves=" << surf.surf_octaves << "\nsurf_intervals=" << surf.surf_intervals
      << "\nsurf_init_step=" << surf.surf_init_step
      << "\nsurf_extended=" << (surf.surf_extended ? 1 : 0)
      << "\nsurf_max_keypoints=" << surf.surf_max_keypoints << "\n";
  return s.str();
}

// ---------------------------------------------------------------- textures and world

namespace {

// Photographs of Debian's opencv-doc examples, in the order walls get them.
const char* const kPhotos[] = {"graf1.png",    "building.jpg",  "box_in_scene.png",
                               "home.jpg",     "baboon.jpg",    "fruits.jpg",
                               "starry_night.jpg", "board.jpg", "leuvenA.jpg",
                               "aero1.jpg",    "smarties.png",  "butterfly.jpg",
                               "messi5.jpg",   "orange.jpg",    "blox.jpg",
                               "stuff.jpg"};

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

// ---------------------------------------------------------------- trajectory and odometry

std::vector<Pose2> makeTrajectory(const SimulatorOptions& o) {
  const double step = o.sim_speed_mps / o.sim_frame_rate_hz;
  const double total = step * (o.sim_frames - 1);
  // A dense polyline of the path, repeated until it is long enough.
  std::vector<Eigen::Vector2d> pts;
  auto appendCurve = [&](const std::function<Eigen::Vector2d(double)>& f, double a, double b,
                         int n) {
    for (int i = pts.empty() ? 0 : 1; i <= n; ++i) pts.push_back(f(a + (b - a) * i / n));
  };
  double length = 0;
  auto computeLength = [&] {
    length = 0;
    for (std::size_t i = 1; i < pts.size(); ++i) length += (pts[i] - pts[i - 1]).norm();
  };
  while (length < total + 1.0) {
    if (o.sim_trajectory == "loop") {
      appendCurve([](double s) { return Eigen::Vector2d(3.3 * std::cos(s), 2.2 * std::sin(s)); },
                  0, kTwoPi, 20000);
    } else if (o.sim_trajectory == "figure8") {
      appendCurve(
          [](double s) {
            return Eigen::Vector2d(3.6 * std::sin(s), 2.4 * std::sin(s) * std::cos(s));
          },
          0, kTwoPi, 20000);
    } else {  // corridor: there and back
      appendCurve([](double s) { return Eigen::Vector2d(s, -0.5); }, -10.0, 10.0, 4000);
      appendCurve(
          [](double s) { return Eigen::Vector2d(10.0 + 0.5 * std::cos(s), 0.5 * std::sin(s)); },
          -kPi / 2, kPi / 2, 400);
      appendCurve([](double s) { return Eigen::Vector2d(-s, 0.5); }, -10.0, 10.0, 4000);
      appendCurve(
          [](double s) { return Eigen::Vector2d(-10.0 + 0.5 * std::cos(s), 0.5 * std::sin(s)); },
          kPi / 2, 1.5 * kPi, 400);
    }
    computeLength();
  }
  std::vector<double> cum(pts.size(), 0.0);
  for (std::size_t i = 1; i < pts.size(); ++i) cum[i] = cum[i - 1] + (pts[i] - pts[i - 1]).norm();
  std::vector<Pose2> out;
  out.reserve(static_cast<std::size_t>(o.sim_frames));
  std::size_t j = 1;
  for (int k = 0; k < o.sim_frames; ++k) {
    const double s = step * k;
    while (j + 1 < cum.size() && cum[j] < s) ++j;
    const double u = (s - cum[j - 1]) / std::max(1e-12, cum[j] - cum[j - 1]);
    const Eigen::Vector2d p = pts[j - 1] + u * (pts[j] - pts[j - 1]);
    const Eigen::Vector2d d = pts[j] - pts[j - 1];
    out.emplace_back(p.x(), p.y(), wrapTwoPi(std::atan2(-d.x(), d.y())));
  }
  return out;
}

std::vector<Pose2> makeOdometry(const SimulatorOptions& o, const std::vector<Pose2>& truth) {
  std::vector<Pose2> odo;
  if (truth.empty()) return odo;
  odo.reserve(truth.size());
  odo.push_back(truth[0]);
  const auto model = makeMotionModel(o.motion);
  Rng rng = Rng(o.seed).split(0x0d0);
  for (std::size_t k = 1; k < truth.size(); ++k) {
    const FsrStep st = decomposeFsr(truth[k - 1], truth[k]);
    const double rot = o.sim_turn_scale * st.rot_rad + o.sim_drift_rad_per_m * std::fabs(st.forward_m);
    const Pose2 target = odo.back().compose(st.side_m, st.forward_m, rot);
    odo.push_back(o.sim_odometry_noise ? model->sample(odo.back(), odo.back(), target, rng) : target);
  }
  return odo;
}

std::vector<Pose2> kidnapTrajectory(const SimulatorOptions& o, const std::vector<Pose2>& planned) {
  std::vector<Pose2> out = planned;
  if (o.sim_kidnap_frame < 0) return out;
  const double c = std::cos(o.sim_kidnap_dbeta_rad), s = std::sin(o.sim_kidnap_dbeta_rad);
  for (std::size_t k = static_cast<std::size_t>(o.sim_kidnap_frame); k < out.size(); ++k) {
    const Pose2& p = planned[k];
    out[k] = Pose2(c * p.x - s * p.y + o.sim_kidnap_dx_m, s * p.x + c * p.y + o.sim_kidnap_dy_m,
                   wrapTwoPi(p.beta + o.sim_kidnap_dbeta_rad));
  }
  return out;
}

namespace {

// Intersection of the 2-D ray o + lam d with the wall's floor segment: lam (> 0), or +inf.
double segmentHit(const Wall& w, const Eigen::Vector2d& o, const Eigen::Vector2d& d) {
  const double ex = w.b.x() - w.a.x(), ey = w.b.y() - w.a.y();
  const double den = d.x() * ey - d.y() * ex;
  if (std::fabs(den) < 1e-12) return std::numeric_limits<double>::infinity();
  const double ax = w.a.x() - o.x(), ay = w.a.y() - o.y();
  const double lam = (ax * ey - ay * ex) / den;
  const double mu = (ax * d.y() - ay * d.x()) / den;
  return lam > 1e-9 && mu >= 0 && mu <= 1 ? lam : std::numeric_limits<double>::infinity();
}

double segmentDistance(const Wall& w, const Eigen::Vector2d& p) {
  const Eigen::Vector2d e = w.b - w.a;
  const double u = std::clamp((p - w.a).dot(e) / std::max(1e-18, e.squaredNorm()), 0.0, 1.0);
  return (w.a + u * e - p).norm();
}

}  // namespace

long firstPoseOutsideFreeSpace(const SimWorld& w, const std::vector<Pose2>& path,
                               double clearance_m) {
  // Free space = inside the outer walls and outside every pillar: a ray from the point crosses
  // the walls an odd number of times (1 for the outer box, an even number per pillar). The
  // direction is an odd angle so that it does not run through panel joints.
  const Eigen::Vector2d dir(std::cos(0.3719), std::sin(0.3719));
  for (std::size_t k = 0; k < path.size(); ++k) {
    const Eigen::Vector2d p(path[k].x, path[k].y);
    int crossings = 0;
    bool near = false;
    for (const Wall& wall : w.walls) {
      if (std::isfinite(segmentHit(wall, p, dir))) ++crossings;
      if (segmentDistance(wall, p) < clearance_m) near = true;
    }
    if (near || crossings % 2 == 0) return static_cast<long>(k);
  }
  return -1;
}

bool castRayToWalls(const SimWorld& w, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                    Eigen::Vector3d* hit) {
  const Eigen::Vector2d d2 = dir.head<2>();
  if (d2.squaredNorm() < 1e-18) return false;
  double best = std::numeric_limits<double>::infinity();
  for (const Wall& wall : w.walls) {
    const double lam = segmentHit(wall, origin.head<2>(), d2);
    if (!(lam < best)) continue;
    const double z = origin.z() + lam * dir.z();
    if (z < 0.0 || z > wall.height_m) continue;
    best = lam;
  }
  if (!std::isfinite(best)) return false;
  if (dir.z() < 0.0 && -origin.z() / dir.z() < best) return false;  // the floor first
  if (hit) *hit = origin + best * dir;
  return true;
}

bool castRayToScene(const SimWorld& w, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                    Eigen::Vector3d* hit) {
  if (castRayToWalls(w, origin, dir, hit)) return true;
  if (!(dir.z() < 0.0) || origin.z() <= 0.0) return false;
  const double lam = -origin.z() / dir.z();
  const Eigen::Vector2d p = origin.head<2>() + lam * dir.head<2>();
  // On the floor only inside the walls' bounding box (the room).
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const Wall& wall : w.walls)
    for (const Eigen::Vector2d& q : {wall.a, wall.b}) {
      x0 = std::min(x0, q.x());
      x1 = std::max(x1, q.x());
      y0 = std::min(y0, q.y());
      y1 = std::max(y1, q.y());
    }
  if (p.x() < x0 || p.x() > x1 || p.y() < y0 || p.y() > y1) return false;
  if (hit) *hit = origin + lam * dir;
  return true;
}

std::optional<SimulatorOptions> readSimulatorOptions(const std::string& logDir) {
  const fs::path path = fs::path(logDir) / "simulator.txt";
  std::ifstream in(path);
  if (!in) return std::nullopt;
  ParamSet p;
  std::string texDir = kDefaultTextureDir;
  std::string line;
  int no = 0;
  while (std::getline(in, line)) {
    ++no;
    if (line.empty() || line[0] == '#') continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos)
      throw Error(path.string() + ":" + std::to_string(no) + ": expected name=value");
    const std::string name = line.substr(0, eq), value = line.substr(eq + 1);
    if (name == "texture_dir") {
      texDir = value;
      continue;
    }
    if (name == "texture_source" || name == "allow_procedural_textures") continue;
    if (!p.table().find(name)) continue;  // an option of another version
    std::string why;
    if (!p.setText(name, value, &why))
      throw Error(path.string() + ":" + std::to_string(no) + ": " + why);
  }
  SimulatorOptions o = SimulatorOptions::fromParams(p);
  o.texture_dir = texDir;
  return o;
}

PinholeCamera simulatorCamera(const SimulatorOptions& o) {
  PinholeCamera c = PinholeCamera::fromFov(o.sim_width, o.sim_height, o.sim_hfov_rad);
  c.k1 = o.sim_k1;
  return c;
}

CameraMount simulatorMount(const SimulatorOptions& o) {
  CameraMount m;
  m.height_m = o.sim_camera_height_m;
  m.pitch_rad = o.sim_camera_pitch_rad;
  m.forward_m = o.sim_camera_forward_m;
  return m;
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

// ---------------------------------------------------------------- renderer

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
  for (const Wall& w : world_.walls) best = std::min(best, segmentHit(w, o, d));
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

// ---------------------------------------------------------------- the log

SimulatedLog simulateLog(const SimulatorOptions& o, const std::string& outDir,
                         const ProgressFn& progress) {
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);
  const SimWorld world = makeWorld(o);
  const PinholeCamera cam = simulatorCamera(o);
  const CameraMount mount = simulatorMount(o);
  // The odometry follows the planned path; the truth is kidnapped (see the top).
  const std::vector<Pose2> planned = makeTrajectory(o);
  const std::vector<Pose2> odo = makeOdometry(o, planned);
  const std::vector<Pose2> truth = kidnapTrajectory(o, planned);
  if (o.sim_kidnap_frame >= 0) {
    const long bad = firstPoseOutsideFreeSpace(world, truth, 0.15);
    if (bad >= 0)
      throw Error("parameters 'sim_kidnap_dx_m', 'sim_kidnap_dy_m', 'sim_kidnap_dbeta_rad': the "
                  "kidnapped path leaves the free space (or comes within 0.15 m of a wall) at "
                  "frame " + std::to_string(bad) + " (x " + std::to_string(truth[static_cast<std::size_t>(bad)].x) +
                  ", y " + std::to_string(truth[static_cast<std::size_t>(bad)].y) + ")");
  }
  SurfMapStats surfStats;
  const LandmarkMap map = o.sim_surf_map ? makeSurfLandmarkMap(o, world, truth, &surfStats)
                                         : makeLandmarks(o, world);
  const SimRenderer renderer(world, cam, mount);

  std::error_code ec;
  fs::create_directories(fs::path(outDir) / "images", ec);
  if (!fs::is_directory(fs::path(outDir) / "images"))
    throw Error(outDir + ": cannot create the log folder");

  auto ds = std::make_unique<MemoryDataset>();
  ds->info_.name = "simulated " + o.sim_trajectory + " (seed " + std::to_string(o.seed) + ")";
  ds->info_.format = "native";
  ds->camera_ = cam;
  ds->mount_ = mount;
  BearingSensor bs;
  bs.fov_half_rad = std::atan((0.5 * cam.width) / cam.fx);
  bs.forward_m = mount.forward_m;
  bs.yaw_rad = mount.yaw_rad;
  if (o.sim_bearings) ds->bearing_sensor = bs;
  ds->landmark_map = map;
  const std::size_t n = truth.size();
  ds->frames.resize(n);
  const Rng base(o.seed);
  const Rng noiseBase = base.split(0x1a6e);
  Rng bearingRng = base.split(0xbea7);

  // Frames, bearings (sequential: one stream), then images (parallel, per-frame streams).
  SimulatedLog out;
  out.dir = outDir;
  for (std::size_t k = 0; k < n; ++k) {
    Frame& f = ds->frames[k];
    f.t = static_cast<double>(k) / o.sim_frame_rate_hz;
    f.odometry = odo[k];
    f.ground_truth = truth[k];
    char name[32];
    std::snprintf(name, sizeof name, "images/%06zu.png", k);
    f.image_path = (fs::path(outDir) / name).string();
    ds->ground_truth_track.push_back({f.t, truth[k]});
    if (!o.sim_bearings) continue;
    const Eigen::Vector3d C = mount.centre(truth[k]);
    for (const Landmark& l : map.landmarks) {
      Eigen::Vector2d uv;
      if (!projectWorldPoint(cam, mount, truth[k], l.position, &uv) || !cam.inImage(uv, 1.0))
        continue;
      const Eigen::Vector2d d = l.position.head<2>() - C.head<2>();
      const double dist = d.norm();
      if (dist < 1e-6 || renderer.wallDistance2d(C.head<2>(), d / dist) < dist - 1e-3) continue;
      BearingObservation b;
      b.t = f.t;
      b.landmark_id = l.id;
      b.bearing_rad = wrapPi(bs.bearing(truth[k], l.position.head<2>()) +
                             bearingRng.gaussian(o.sim_bearing_noise_rad));
      b.range_ref_m = dist;
      f.bearings.push_back(b);
      ++out.bearings;
    }
  }

  std::atomic<std::size_t> nextFrame{0}, done{0};
  std::atomic<bool> cancelled{false};
  std::mutex errMutex, progressMutex;
  std::string error;
  const std::vector<int> pngParams = {cv::IMWRITE_PNG_COMPRESSION, 1};
  auto worker = [&] {
    for (;;) {
      if (cancelled.load()) return;
      const std::size_t k = nextFrame.fetch_add(1);
      if (k >= n) return;
      try {
        const cv::Mat img = renderer.render(truth[k], o.sim_image_noise, &noiseBase, k);
        if (!cv::imwrite(ds->frames[k].image_path, img, pngParams))
          throw Error(ds->frames[k].image_path + ": cannot write image");
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(errMutex);
        if (error.empty()) error = e.what();
        cancelled = true;
        return;
      }
      const std::size_t d = ++done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progressMutex);
        if (!cancelled.load() && !progress(d, n)) cancelled = true;
      }
    }
  };
  const int threads = std::max(1, std::min<int>(o.sim_threads, static_cast<int>(n)));
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (!error.empty()) throw Error(error);
  if (cancelled.load()) throw Error("simulation cancelled");

  ds->finalize();
  writeNativeLog(*ds, outDir);
  writeFileAtomic((fs::path(outDir) / "simulator.txt").string(),
                  "# the simulator options that made this log (monoscope simulator version " +
                      std::to_string(kSimulatorVersion) + ")\n" + o.canonical() +
                      "texture_source=" + world.texture_source + "\n");
  out.frames = n;
  out.landmarks = map.size();
  if (o.sim_surf_map)
    out.notes.push_back("SURF landmark map: " + std::to_string(surfStats.landmarks) +
                        " landmarks from " + std::to_string(surfStats.views) + " views (" +
                        std::to_string(surfStats.keypoints) + " keypoints, " +
                        std::to_string(surfStats.wall_hits) + " on walls)");
  out.texture_source = world.texture_source;
  if (world.texture_source == "procedural")
    out.notes.push_back("no photographs in " + o.texture_dir +
                        ": procedural textures were used (install opencv-doc for photographs)");
  return out;
}

// ---------------------------------------------------------------- the demo cache

std::string demoCacheRoot() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return (fs::path(x) / "monoscope").string();
  if (const char* h = std::getenv("HOME"); h && *h)
    return (fs::path(h) / ".cache" / "monoscope").string();
  return (fs::temp_directory_path() / "monoscope-cache").string();
}

std::string ensureDemoLog(const ParamSet& p, const ProgressFn& progress,
                          const std::string& cacheRoot) {
  const SimulatorOptions o = SimulatorOptions::fromParams(p);
  // The key: the generator version, every option, and the textures that are present.
  std::string key = "v" + std::to_string(kSimulatorVersion) + "\n" + o.canonical();
  for (const char* name : kPhotos) {
    std::error_code ec;
    const auto sz = fs::file_size(fs::path(o.texture_dir) / name, ec);
    key += std::string(name) + "=" + (ec ? std::string("-") : std::to_string(sz)) + "\n";
  }
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char c : key) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  const fs::path root = cacheRoot.empty() ? fs::path(demoCacheRoot()) : fs::path(cacheRoot);
  const fs::path dir = root / ("demo-v" + std::to_string(kSimulatorVersion) + "-" + hex);
  const fs::path done = dir / ".complete";
  std::error_code ec;
  if (fs::exists(done, ec)) return dir.string();
  fs::create_directories(root, ec);
  if (!fs::is_directory(root)) throw Error(root.string() + ": cannot create the demo cache folder");
  const fs::path tmp = root / (".tmp-" + std::string(hex) + "-" + std::to_string(::getpid()));
  fs::remove_all(tmp, ec);
  try {
    simulateLog(o, tmp.string(), progress);
    // Image paths in images.txt are relative, so the folder can be renamed.
    writeFileAtomic((tmp / ".complete").string(), key);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  fs::rename(tmp, dir, ec);
  if (ec) {
    // Another process finished first: use its log.
    fs::remove_all(tmp, ec);
    if (!fs::exists(done)) throw Error(dir.string() + ": cannot store the demo log in the cache");
  }
  return dir.string();
}

}  // namespace monoscope
