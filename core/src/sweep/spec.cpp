// Sweep specs: parsing (every error names the field), expansion into runs, run command lines.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "monoscope/error.h"
#include "monoscope/params.h"
#include "monoscope/sweep.h"

namespace monoscope {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string fmtNumber(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string goalBound(double v) { return fmtNumber(v); }

// A scalar JSON value as the text --set takes.
std::string scalarText(const json& v, const std::string& where) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) return fmtNumber(v.get<double>());
  throw Error(where + ": must be a number, a string or true/false");
}

struct Ctx {
  std::string source;
  fs::path base;
  [[noreturn]] void fail(const std::string& field, const std::string& why) const {
    throw Error(source + ": " + field + ": " + why);
  }
  std::string path(const std::string& p) const {
    const fs::path q(p);
    return (q.is_absolute() ? q : base / q).lexically_normal().string();
  }
};

void checkAssignment(const Ctx& c, const std::string& field, const std::string& name,
                     const std::string& value) {
  ParamSet p;
  std::string why;
  if (name == "seed") c.fail(field, "the seed is set by \"seeds\", not here");
  if (!p.setText(name, value, &why)) c.fail(field, why);
}

std::vector<std::string> stringList(const Ctx& c, const json& v, const std::string& field) {
  if (!v.is_array()) c.fail(field, "must be a list of strings");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_string()) c.fail(field + "[" + std::to_string(i) + "]", "must be a string");
    out.push_back(v[i].get<std::string>());
  }
  return out;
}

SweepDataset parseDataset(const Ctx& c, const json& v, std::size_t i) {
  const std::string field = "datasets[" + std::to_string(i) + "]";
  SweepDataset d;
  if (v.is_string()) {
    d.path = c.path(v.get<std::string>());
    d.name = fs::path(v.get<std::string>()).filename().string();
    if (d.name.empty()) d.name = v.get<std::string>();
    return d;
  }
  if (!v.is_object()) c.fail(field, "must be a path or an object {\"name\", \"path\"|\"args\"|\"simulate\"}");
  for (const auto& [k, x] : v.items())
    if (k != "name" && k != "path" && k != "args" && k != "simulate")
      c.fail(field + "." + k, "unknown field (expected name, path, args or simulate)");
  const int kinds = int(v.contains("path")) + int(v.contains("args")) + int(v.contains("simulate"));
  if (kinds != 1) c.fail(field, "give exactly one of \"path\", \"args\", \"simulate\"");
  if (!v.contains("name") || !v["name"].is_string() || v["name"].get<std::string>().empty())
    c.fail(field + ".name", "a non-empty string is required");
  d.name = v["name"].get<std::string>();
  if (v.contains("path")) {
    if (!v["path"].is_string()) c.fail(field + ".path", "must be a string");
    d.path = c.path(v["path"].get<std::string>());
  } else if (v.contains("args")) {
    // Arguments that name existing files relative to the spec are made absolute.
    for (const auto& a : stringList(c, v["args"], field + ".args")) {
      const bool file = !a.empty() && a[0] != '-' && !fs::path(a).is_absolute() &&
                        fs::exists(c.base / a);
      d.args.push_back(file ? c.path(a) : a);
    }
  } else {
    const json& s = v["simulate"];
    if (!s.is_object()) c.fail(field + ".simulate", "must be an object {\"set\": {...}, \"seed\": S}");
    d.simulate = true;
    for (const auto& [k, x] : s.items()) {
      if (k == "seed") {
        if (!x.is_number_integer()) c.fail(field + ".simulate.seed", "must be an integer");
        d.simulate_seed = x.get<long long>();
      } else if (k == "set") {
        if (!x.is_object()) c.fail(field + ".simulate.set", "must be an object of parameter values");
        for (const auto& [n, val] : x.items()) {
          const std::string f = field + ".simulate.set." + n;
          const std::string text = scalarText(val, c.source + ": " + f);
          checkAssignment(c, f, n, text);
          d.simulate_set.push_back(n + "=" + text);
        }
      } else {
        c.fail(field + ".simulate." + k, "unknown field (expected set or seed)");
      }
    }
  }
  return d;
}

}  // namespace

std::string SweepGoal::label() const {
  if (min && max) return goalBound(*min) + "<=" + figure + "<=" + goalBound(*max);
  if (max) return figure + "<=" + goalBound(*max);
  return figure + ">=" + goalBound(*min);
}

bool SweepGoal::met(double v) const {
  if (std::isnan(v)) return false;
  return (!min || v >= *min) && (!max || v <= *max);
}

std::vector<std::string> SweepRun::sets() const {
  std::vector<std::string> out;
  for (const auto& [n, v] : grid) out.push_back(n + "=" + v);
  out.push_back("seed=" + std::to_string(seed));
  return out;
}

namespace {
SweepSpec parseSweepSpecChecked(const std::string& text, const std::string& source,
                                const std::string& baseDir) {
  Ctx c{source, fs::path(baseDir.empty() ? "." : baseDir)};
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    std::string msg = e.what();
    const auto p = msg.find("parse error");
    throw Error(source + ": " + (p == std::string::npos ? msg : msg.substr(p)));
  }
  if (!doc.is_object() || doc.value("format", std::string()) != "monoscope-sweep")
    c.fail("format", "not a Monoscope sweep spec (expected \"format\": \"monoscope-sweep\")");
  if (!doc.contains("version") || !doc["version"].is_number_integer() ||
      doc["version"].get<int>() != SweepSpec::kVersion)
    c.fail("version", "unsupported sweep spec version (expected \"version\": 1)");
  static const std::set<std::string> known = {"format", "version", "comment", "subcommand", "args",
                                              "datasets", "seeds", "params", "grid", "set",
                                              "goals", "figures"};
  for (const auto& [k, v] : doc.items())
    if (!known.count(k)) c.fail(k, "unknown field");

  SweepSpec s;
  s.source = source;
  if (!doc.contains("subcommand") || !doc["subcommand"].is_string())
    c.fail("subcommand", "a string is required (localize, slam, odometry, match, ...)");
  s.subcommand = doc["subcommand"].get<std::string>();
  static const std::set<std::string> forbidden = {"sweep", "sweep-run", "sweep-report", "params"};
  if (s.subcommand.empty() || forbidden.count(s.subcommand))
    c.fail("subcommand", "'" + s.subcommand + "' cannot be swept");
  if (doc.contains("args")) {
    s.args = stringList(c, doc["args"], "args");
    for (std::size_t i = 0; i < s.args.size(); ++i)
      if (s.args[i] == "--out" || s.args[i] == "--dataset" || s.args[i] == "--params" ||
          s.args[i] == "--set")
        c.fail("args[" + std::to_string(i) + "]",
               s.args[i] + " is given by the sweep (datasets, params, grid, set)");
  }

  if (!doc.contains("datasets") || !doc["datasets"].is_array() || doc["datasets"].empty())
    c.fail("datasets", "a non-empty list is required");
  std::set<std::string> names;
  for (std::size_t i = 0; i < doc["datasets"].size(); ++i) {
    s.datasets.push_back(parseDataset(c, doc["datasets"][i], i));
    if (!names.insert(s.datasets.back().name).second)
      c.fail("datasets[" + std::to_string(i) + "].name",
             "'" + s.datasets.back().name + "' is used twice");
  }

  if (!doc.contains("seeds")) c.fail("seeds", "a list of seeds or {\"from\": A, \"count\": N} is required");
  const json& seeds = doc["seeds"];
  if (seeds.is_object()) {
    for (const auto& [k, v] : seeds.items())
      if (k != "from" && k != "count") c.fail("seeds." + k, "unknown field (expected from, count)");
    if (!seeds.contains("from") || !seeds["from"].is_number_integer() || seeds["from"].get<long long>() < 0)
      c.fail("seeds.from", "an integer >= 0 is required");
    if (!seeds.contains("count") || !seeds["count"].is_number_integer() ||
        seeds["count"].get<long long>() < 1 || seeds["count"].get<long long>() > 100000)
      c.fail("seeds.count", "an integer in [1, 100000] is required");
    if (seeds["from"].get<long long>() > std::numeric_limits<long long>::max() - seeds["count"].get<long long>())
      c.fail("seeds.from", "from + count - 1 must be a valid seed");
    for (long long k = 0; k < seeds["count"].get<long long>(); ++k)
      s.seeds.push_back(seeds["from"].get<long long>() + k);
  } else if (seeds.is_array() && !seeds.empty()) {
    std::set<long long> seen;
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      const std::string f = "seeds[" + std::to_string(i) + "]";
      if (!seeds[i].is_number_integer() || seeds[i].get<long long>() < 0)
        c.fail(f, "must be an integer >= 0");
      if (!seen.insert(seeds[i].get<long long>()).second) c.fail(f, "repeated seed");
      s.seeds.push_back(seeds[i].get<long long>());
    }
  } else {
    c.fail("seeds", "a non-empty list of seeds or {\"from\": A, \"count\": N} is required");
  }
  {
    ParamSet p;
    std::string why;
    for (std::size_t i = 0; i < s.seeds.size(); ++i)
      if (!p.setText("seed", std::to_string(s.seeds[i]), &why))
        c.fail("seeds[" + std::to_string(i) + "]", why);
  }

  if (doc.contains("params")) {
    const auto files = stringList(c, doc["params"], "params");
    for (std::size_t i = 0; i < files.size(); ++i) {
      const std::string p = c.path(files[i]);
      ParamSet ps;
      try {
        ps.load(p);
      } catch (const Error& e) {
        c.fail("params[" + std::to_string(i) + "]", e.what());
      }
      s.param_files.push_back(p);
    }
  }
  if (doc.contains("grid")) {
    if (!doc["grid"].is_object()) c.fail("grid", "must be an object {\"name\": [values], ...}");
    for (const auto& [n, vals] : doc["grid"].items()) {
      const std::string f = "grid." + n;
      if (!vals.is_array() || vals.empty()) c.fail(f, "must be a non-empty list of values");
      std::vector<std::string> texts;
      for (std::size_t i = 0; i < vals.size(); ++i) {
        const std::string fi = f + "[" + std::to_string(i) + "]";
        texts.push_back(scalarText(vals[i], source + ": " + fi));
        checkAssignment(c, fi, n, texts.back());
      }
      s.grid.emplace_back(n, texts);
    }
  }
  if (doc.contains("set")) {
    if (!doc["set"].is_object()) c.fail("set", "must be an object {\"name\": value, ...}");
    for (const auto& [n, v] : doc["set"].items()) {
      const std::string value = scalarText(v, source + ": set." + n);
      checkAssignment(c, "set." + n, n, value);
      for (const auto& g : s.grid)
        if (g.first == n) c.fail("set." + n, "also in \"grid\"");
      s.set.emplace_back(n, value);
    }
  }
  if (doc.contains("goals")) {
    if (!doc["goals"].is_array()) c.fail("goals", "must be a list of {\"figure\", \"min\"|\"max\"}");
    for (std::size_t i = 0; i < doc["goals"].size(); ++i) {
      const json& g = doc["goals"][i];
      const std::string f = "goals[" + std::to_string(i) + "]";
      if (!g.is_object()) c.fail(f, "must be an object {\"figure\", \"min\"|\"max\"}");
      SweepGoal goal;
      for (const auto& [k, v] : g.items()) {
        if (k == "figure") {
          if (!v.is_string() || v.get<std::string>().empty()) c.fail(f + ".figure", "must be a figure name");
          goal.figure = v.get<std::string>();
        } else if (k == "min" || k == "max") {
          if (!v.is_number() || !std::isfinite(v.get<double>())) c.fail(f + "." + k, "must be a finite number");
          (k == "min" ? goal.min : goal.max) = v.get<double>();
        } else {
          c.fail(f + "." + k, "unknown field (expected figure, min, max)");
        }
      }
      if (goal.figure.empty()) c.fail(f + ".figure", "is required");
      if (!goal.min && !goal.max) c.fail(f, "give \"min\" and/or \"max\"");
      if (goal.min && goal.max && *goal.min > *goal.max) c.fail(f, "min > max");
      s.goals.push_back(goal);
    }
  }
  if (doc.contains("figures")) s.figures = stringList(c, doc["figures"], "figures");
  // Bounded work: the cross product is counted (without overflow) before it is expanded.
  {
    constexpr std::size_t kMaxRuns = 100000;
    std::size_t n = s.datasets.size() * std::max<std::size_t>(1, s.param_files.size());
    for (const auto& g : s.grid) n = n > kMaxRuns ? n : n * g.second.size();
    n = n > kMaxRuns ? n : n * s.seeds.size();
    if (n > kMaxRuns)
      c.fail(s.grid.empty() ? "seeds" : "grid",
             "the sweep has more than " + std::to_string(kMaxRuns) +
                 " runs (datasets x params x grid values x seeds); split it");
  }
  // Every configuration's parameters together must pass the modules' rules (e.g.
  // mcl_kld_min_particles <= mcl_particles), before anything runs.
  const auto runs = expandSweep(s);
  for (std::size_t i = 0; i < runs.size(); i += s.seeds.size()) {
    const SweepRun& r = runs[i];
    ParamSet p;
    if (!r.param_file.empty()) p.load(r.param_file);
    std::string why, what;
    for (const auto& [n, v] : s.set) p.applyOverride(n + "=" + v, &why);
    for (const auto& [n, v] : r.grid) {
      p.applyOverride(n + "=" + v, &why);
      what += (what.empty() ? "" : ", ") + n + "=" + v;
    }
    if (!p.validate(&why))
      c.fail(s.grid.empty() ? (s.param_files.empty() ? "set" : "params") : "grid",
             "configuration " + r.config_id + " (" + s.datasets[r.dataset].name +
                 (r.param_file.empty() ? "" : ", " + fs::path(r.param_file).filename().string()) +
                 (what.empty() ? "" : ", " + what) + "): " + why);
  }
  return s;
}
}  // namespace

// nlohmann's other exceptions (out_of_range.406 for a number such as 1e1013 inside the parser,
// type_error from an accessor) become the spec's Error; fuzz_sweep found the first.
SweepSpec parseSweepSpec(const std::string& text, const std::string& source,
                         const std::string& baseDir) {
  try {
    return parseSweepSpecChecked(text, source, baseDir);
  } catch (const json::exception& e) {
    const std::string msg = e.what();
    const auto b = msg.find("] ");
    throw Error(source + ": not a readable sweep spec (" +
                (b == std::string::npos ? msg : msg.substr(b + 2)) + ")");
  }
}

SweepSpec loadSweepSpec(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw Error(path + ": cannot open the sweep spec");
  std::stringstream ss;
  ss << f.rdbuf();
  const fs::path p(path);
  return parseSweepSpec(ss.str(), path, fs::absolute(p).parent_path().string());
}

std::vector<SweepRun> expandSweep(const SweepSpec& spec) {
  // Axes, slowest first: dataset, parameter file, grid values (in spec order), seed.
  std::vector<std::size_t> sizes = {spec.datasets.size(), std::max<std::size_t>(1, spec.param_files.size())};
  for (const auto& g : spec.grid) sizes.push_back(g.second.size());
  std::size_t configs = 1;
  for (std::size_t n : sizes) configs *= n;
  std::vector<SweepRun> runs;
  for (std::size_t c = 0; c < configs; ++c) {
    std::vector<std::size_t> k(sizes.size());
    std::size_t rest = c;
    for (std::size_t a = sizes.size(); a-- > 0;) {
      k[a] = rest % sizes[a];
      rest /= sizes[a];
    }
    for (long long seed : spec.seeds) {
      SweepRun r;
      r.index = runs.size();
      char id[32];
      std::snprintf(id, sizeof id, "r%04zu", r.index);
      r.id = id;
      r.config = c;
      std::snprintf(id, sizeof id, "c%02zu", c);
      r.config_id = id;
      r.dataset = k[0];
      r.seed = seed;
      if (!spec.param_files.empty()) r.param_file = spec.param_files[k[1]];
      for (std::size_t g = 0; g < spec.grid.size(); ++g)
        r.grid.emplace_back(spec.grid[g].first, spec.grid[g].second[k[2 + g]]);
      runs.push_back(std::move(r));
    }
  }
  return runs;
}

bool sweepSubcommandWritesFolder(const std::string& sub) {
  return sub != "match" && sub != "eval" && sub != "assign" && sub != "features";
}

std::vector<std::string> sweepRunArgv(const SweepSpec& spec, const SweepRun& run,
                                      const std::string& datasetPath, const std::string& out) {
  const SweepDataset& d = spec.datasets.at(run.dataset);
  std::vector<std::string> a = {spec.subcommand};
  if (!d.args.empty()) {
    a.insert(a.end(), d.args.begin(), d.args.end());
  } else {
    a.push_back("--dataset");
    a.push_back(datasetPath.empty() ? d.path : datasetPath);
  }
  a.insert(a.end(), spec.args.begin(), spec.args.end());
  if (!run.param_file.empty()) {
    a.push_back("--params");
    a.push_back(run.param_file);
  }
  for (const auto& [n, v] : spec.set) {
    a.push_back("--set");
    a.push_back(n + "=" + v);
  }
  for (const auto& s : run.sets()) {
    a.push_back("--set");
    a.push_back(s);
  }
  if (sweepSubcommandWritesFolder(spec.subcommand)) {
    a.push_back("--out");
    a.push_back(out);
  }
  return a;
}

}  // namespace monoscope
