// A sweep run's result.json: written atomically, read back for the merge and for resuming.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "monoscope/error.h"
#include "monoscope/sweep.h"

namespace monoscope {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

void writeSweepResult(const std::string& path, const SweepResult& r) {
  ordered_json j;
  j["format"] = "monoscope-sweep-result";
  j["version"] = SweepResult::kVersion;
  j["index"] = r.index;
  j["id"] = r.id;
  j["config"] = r.config_id;
  j["dataset"] = r.dataset;
  j["seed"] = r.seed;
  j["param_file"] = r.param_file;
  ordered_json g = ordered_json::object();
  for (const auto& [n, v] : r.grid) g[n] = v;
  j["grid"] = g;
  j["command"] = r.command;
  j["monoscope_version"] = r.version;
  j["exit_status"] = r.exit_status;
  j["error"] = r.error;
  ordered_json f = ordered_json::object();
  for (const auto& [n, v] : r.figures) {
    if (std::isfinite(v)) f[n] = v;
    else f[n] = nullptr;  // JSON has no NaN: a figure the run could not give
  }
  j["figures"] = f;
  j["timings"] = {{"wall_s", r.wall_s}, {"cpu_s", r.cpu_s}, {"max_rss_mb", r.max_rss_mb}};
  try {
    j["params"] = ordered_json::parse(r.params_json.empty() ? "{}" : r.params_json);
  } catch (const nlohmann::json::exception&) {
    j["params"] = r.params_json;
  }
  writeFileAtomically(path, j.dump(2) + "\n");
}

SweepResult readSweepResult(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw Error(path + ": no result");
  std::stringstream ss;
  ss << f.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::exception& e) {  // parse_error, out_of_range.406 (1e400)
    throw Error(path + ": " + e.what());
  }
  if (!j.is_object() || j.value("format", std::string()) != "monoscope-sweep-result" ||
      j.value("version", 0) != SweepResult::kVersion)
    throw Error(path + ": not a sweep result (expected \"format\": \"monoscope-sweep-result\", "
                       "\"version\": 1)");
  SweepResult r;
  try {
    r.index = j.at("index").get<std::size_t>();
    r.id = j.at("id").get<std::string>();
    r.config_id = j.at("config").get<std::string>();
    r.dataset = j.at("dataset").get<std::string>();
    r.seed = j.at("seed").get<long long>();
    r.param_file = j.at("param_file").get<std::string>();
    for (const auto& [n, v] : j.at("grid").items()) r.grid.emplace_back(n, v.get<std::string>());
    r.command = j.at("command").get<std::vector<std::string>>();
    r.version = j.at("monoscope_version").get<std::string>();
    r.exit_status = j.at("exit_status").get<int>();
    r.error = j.at("error").get<std::string>();
    for (const auto& [n, v] : j.at("figures").items())
      r.figures[n] = v.is_null() ? std::nan("") : v.get<double>();
    const auto& t = j.at("timings");
    r.wall_s = t.at("wall_s").get<double>();
    r.cpu_s = t.at("cpu_s").get<double>();
    r.max_rss_mb = t.at("max_rss_mb").get<double>();
    r.params_json = j.at("params").dump(2);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": incomplete sweep result: " + e.what());
  }
  return r;
}

bool sweepResultDone(const std::string& path) {
  if (!fs::exists(path)) return false;
  try {
    return readSweepResult(path).ok();
  } catch (const Error&) {
    return false;
  }
}

}  // namespace monoscope
