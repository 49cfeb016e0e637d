// monoscope-cli simulate: generate a synthetic log with ground truth in the native format.
#include <cstdio>
#include <iostream>

#include "cli.h"
#include "monoscope/error.h"
#include "monoscope/simulator.h"

namespace monoscope::cli {
namespace {

int runSimulate(const Args& a) {
  ParamSet p = paramsFromArgs(a);
  if (a.has("seed")) {
    std::string why;
    if (!p.set("seed", static_cast<double>(a.integer("seed")), &why))
      throw UsageError("--seed: " + why);
  }
  SimulatorOptions o = SimulatorOptions::fromParams(p);
  if (a.has("textures")) o.texture_dir = a.value("textures");
  if (a.has("no-procedural")) o.allow_procedural_textures = false;
  std::string why;
  if (!o.IsValid(&why)) throw Error(why);

  std::string out;
  SimulatedLog log;
  auto progress = [](std::size_t done, std::size_t total) {
    if (done == total || done % 25 == 0) std::fprintf(stderr, "\rsimulate: frame %zu/%zu", done, total);
    if (done == total) std::fputc('\n', stderr);
    return true;
  };
  if (a.has("demo")) {
    if (a.has("out")) throw UsageError("--demo and --out exclude each other");
    out = ensureDemoLog(p, progress);
    std::printf("%s\n", out.c_str());
    return 0;
  }
  if (!a.has("out")) throw UsageError("missing required option --out (or --demo)");
  out = a.value("out");
  log = simulateLog(o, out, progress);
  for (const auto& n : log.notes) std::fprintf(stderr, "simulate: note: %s\n", n.c_str());
  std::fprintf(stderr, "simulate: %zu frames, %zu landmarks, %zu bearings, textures: %s\n",
               log.frames, log.landmarks, log.bearings, log.texture_source.c_str());
  std::printf("%s\n", out.c_str());
  return 0;
}

Command makeCommand() {
  Command c;
  c.name = "simulate";
  c.summary = "generate a synthetic log (images, odometry, ground truth, landmarks)";
  c.usage = "monoscope-cli simulate --out DIR --seed S [--set sim_trajectory=loop|figure8|corridor ...]";
  c.details =
      "Renders a world of textured walls by ray casting along a loop, figure-eight or corridor\n"
      "path and writes a native log (docs/log-format.md) into DIR: images/NNNNNN.png,\n"
      "odometry.txt, groundtruth.txt, images.txt, landmarks.txt, bearings.txt, manifest.txt.\n"
      "The same options and seed give the same files. The odometry takes the motion model's\n"
      "noise (motion_model, alpha_*) and the bias sim_turn_scale / sim_drift_rad_per_m.\n"
      "Textures are the photographs of Debian's opencv-doc (--textures DIR to change); without\n"
      "them, procedural textures are used unless --no-procedural is given.\n"
      "--demo generates the app's demo log once into the cache ($XDG_CACHE_HOME/monoscope or\n"
      "~/.cache/monoscope) and prints its folder. Prints the log folder on stdout.";
  c.options = {{"out", 1, false, "DIR", "output folder (created)"},
               {"seed", 1, false, "S", "random seed (default: the seed parameter, 42)"},
               {"textures", 1, false, "DIR", "folder with the texture photographs"},
               {"no-procedural", 0, false, "", "fail instead of using procedural textures"},
               {"demo", 0, false, "", "generate (once) and print the cached demo log"}};
  for (auto& o : paramOptions()) c.options.push_back(o);
  c.run = runSimulate;
  return c;
}

const Registrar reg{makeCommand()};

}  // namespace
}  // namespace monoscope::cli
