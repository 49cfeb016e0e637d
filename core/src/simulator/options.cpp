// The simulator's options: parameters, validation, canonical text, simulator.txt (simulator.h).
#include <fstream>
#include <filesystem>
#include <sstream>

#include "monoscope/error.h"
#include "monoscope/simulator.h"

namespace monoscope {

namespace fs = std::filesystem;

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

}  // namespace monoscope
