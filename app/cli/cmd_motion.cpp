// monoscope-cli motion: sample poses from a motion model for one odometry step.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "cli.h"
#include "monoscope/error.h"
#include "monoscope/motion.h"

namespace monoscope::cli {
namespace {

int runMotion(const Args& a) {
  ParamSet p = paramsFromArgs(a);
  if (a.has("model")) {
    std::string why;
    if (!p.setText("motion_model", a.value("model"), &why)) throw UsageError("--model: " + why);
  }
  if (a.has("seed")) {
    std::string why;
    if (!p.set("seed", static_cast<double>(a.integer("seed")), &why))
      throw UsageError("--seed: " + why);
  }
  const Pose2 from(a.number("from", 0), a.number("from", 1), a.number("from", 2));
  const Pose2 to(a.number("to", 0), a.number("to", 1), a.number("to", 2));
  const long long n = a.has("samples") ? a.integer("samples") : 1;
  if (n < 0 || n > 100000000) throw UsageError("--samples must be in [0, 1e8]");

  const auto model = makeMotionModel(MotionOptions::fromParams(p));
  Rng rng(p.seed());
  // Each sample starts at the odometry start pose: the spread around --to is the model's noise.
  for (long long i = 0; i < n; ++i) {
    const Pose2 s = model->sample(from, from, to, rng);
    std::printf("%.9g %.9g %.9g\n", s.x, s.y, s.beta);
  }
  return std::fflush(stdout) == 0 ? 0 : 1;
}

Command makeCommand() {
  Command c;
  c.name = "motion";
  c.summary = "sample poses from a motion model for one odometry step";
  c.usage =
      "monoscope-cli motion --model fsr|rfr --from X Y BETA --to X Y BETA --samples N "
      "--seed S [--set alpha_for=...]";
  c.details =
      "Prints one sampled pose per line as 'x y beta' (metres, radians; beta = 0 faces +y,\n"
      "counter-clockwise, wrapped to [0, 2pi)). Each sample applies the odometry step\n"
      "--from -> --to to the pose --from with the model's noise. The alphas scale standard\n"
      "deviations; see 'monoscope-cli params' for their units and ranges.";
  c.options = {{"model", 1, false, "fsr|rfr", "motion model (default: the motion_model parameter)"},
               {"from", 3, false, "X Y BETA", "odometry pose at t-1 (required)"},
               {"to", 3, false, "X Y BETA", "odometry pose at t (required)"},
               {"samples", 1, false, "N", "number of samples (default 1)"},
               {"seed", 1, false, "S", "random seed (default: the seed parameter, 42)"}};
  for (auto& o : paramOptions()) c.options.push_back(o);
  c.run = runMotion;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
