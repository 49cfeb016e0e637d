// The merge of a sweep: every run's result.json into runs.csv (a row per run), summary.csv (a
// row per configuration: median, 10th/90th percentile, min, max, goals met) and timings.csv.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>

#include "monoscope/error.h"
#include "monoscope/sweep.h"

namespace monoscope {
namespace {

namespace fs = std::filesystem;

std::string num(double v, const char* fmt = "%.9g") {
  if (std::isnan(v)) return "nan";
  char b[40];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c == '\n' || c == '\r' ? ' ' : c;
  }
  return q + "\"";
}

// Figures in report order: the spec's list first, then the rest by name.
std::vector<std::string> figureOrder(const SweepSpec& spec, const std::set<std::string>& seen) {
  std::vector<std::string> out;
  for (const auto& f : spec.figures)
    if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
  for (const auto& f : seen)
    if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
  return out;
}

}  // namespace

double sweepPercentile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - double(lo)) * (v[hi] - v[lo]);
}

SweepTables mergeSweep(const SweepSpec& spec, const std::vector<SweepRun>& runs,
                       const std::string& dir) {
  SweepTables t;
  std::vector<std::optional<SweepResult>> results(runs.size());
  std::vector<std::string> readErrors(runs.size());
  std::set<std::string> seen;
  for (const auto& r : runs) {
    const fs::path p = fs::path(dir) / "runs" / r.id / "result.json";
    if (!fs::exists(p)) continue;
    try {
      results[r.index] = readSweepResult(p.string());
      for (const auto& [n, v] : results[r.index]->figures) seen.insert(n);
    } catch (const Error& e) {
      readErrors[r.index] = e.what();
    }
  }
  const std::vector<std::string> figs = figureOrder(spec, seen);
  const bool files = !spec.param_files.empty();
  std::vector<std::string> configCols = {"dataset"};
  if (files) configCols.push_back("params_file");
  for (const auto& g : spec.grid) configCols.push_back(g.first);

  auto configCells = [&](const SweepRun& r) {
    std::vector<std::string> c = {spec.datasets[r.dataset].name};
    if (files) c.push_back(fs::path(r.param_file).filename().string());
    for (const auto& g : r.grid) c.push_back(g.second);
    return c;
  };

  t.runs.header = {"run", "config"};
  t.runs.header.insert(t.runs.header.end(), configCols.begin(), configCols.end());
  for (const char* h : {"seed", "status", "exit_status", "error"}) t.runs.header.push_back(h);
  t.runs.header.insert(t.runs.header.end(), figs.begin(), figs.end());
  t.timings.header = {"run", "config", "seed", "wall_s", "cpu_s", "max_rss_mb"};

  for (const auto& r : runs) {
    std::vector<std::string> row = {r.id, r.config_id};
    for (auto& c : configCells(r)) row.push_back(c);
    row.push_back(std::to_string(r.seed));
    const auto& res = results[r.index];
    if (!res) {
      const bool unreadable = !readErrors[r.index].empty();
      row.push_back(unreadable ? "failed" : "missing");
      row.push_back("");
      row.push_back(unreadable ? readErrors[r.index] : "no result.json");
      (unreadable ? t.failed : t.missing)++;
      for (std::size_t i = 0; i < figs.size(); ++i) row.push_back("");
    } else {
      row.push_back(res->ok() ? "ok" : "failed");
      row.push_back(std::to_string(res->exit_status));
      row.push_back(res->error);
      if (!res->ok()) ++t.failed;
      for (const auto& f : figs) {
        auto it = res->figures.find(f);
        row.push_back(it == res->figures.end() ? "" : num(it->second));
      }
      t.timings.rows.push_back({r.id, r.config_id, std::to_string(r.seed), num(res->wall_s, "%.3f"),
                                num(res->cpu_s, "%.3f"), num(res->max_rss_mb, "%.1f")});
    }
    t.runs.rows.push_back(std::move(row));
  }

  t.summary.header = {"config"};
  t.summary.header.insert(t.summary.header.end(), configCols.begin(), configCols.end());
  for (const char* h : {"runs", "ok", "failed", "missing"}) t.summary.header.push_back(h);
  for (const auto& f : figs)
    for (const char* s : {"_n", "_median", "_p10", "_p90", "_min", "_max"})
      t.summary.header.push_back(f + s);
  for (const auto& g : spec.goals) t.summary.header.push_back("goal " + g.label());
  // One summary row: the configuration's cells, the run counts, each figure's statistics over
  // the values `values(figure)` gives, and each goal's count over them.
  auto summaryRow = [&](std::vector<std::string> row, std::size_t n, std::size_t ok,
                        std::size_t failed, std::size_t missing,
                        const std::function<std::vector<double>(const std::string&)>& values) {
    for (std::size_t k : {n, ok, failed, missing}) row.push_back(std::to_string(k));
    for (const auto& f : figs) {
      const auto v = values(f);
      row.push_back(std::to_string(v.size()));
      for (double q : {0.5, 0.1, 0.9, 0.0, 1.0}) row.push_back(num(sweepPercentile(v, q)));
    }
    for (const auto& g : spec.goals) {
      std::size_t k = 0;
      for (double x : values(g.figure)) k += g.met(x) ? 1 : 0;
      row.push_back(std::to_string(k));
    }
    t.summary.rows.push_back(std::move(row));
  };
  auto figureOf = [&](std::size_t i, const std::string& f) {
    const auto& res = results[i];
    if (!res || !res->ok()) return std::nan("");
    auto it = res->figures.find(f);
    return it == res->figures.end() ? std::nan("") : it->second;
  };
  for (std::size_t b = 0; b < runs.size();) {
    std::size_t e = b;
    while (e < runs.size() && runs[e].config == runs[b].config) ++e;
    std::vector<std::string> row = {runs[b].config_id};
    for (auto& c : configCells(runs[b])) row.push_back(c);
    std::size_t ok = 0, failed = 0, missing = 0;
    for (std::size_t i = b; i < e; ++i) {
      const auto& res = results[i];
      if (res && res->ok()) ++ok;
      else if (res || !readErrors[i].empty()) ++failed;
      else ++missing;
    }
    summaryRow(std::move(row), e - b, ok, failed, missing, [&](const std::string& f) {
      std::vector<double> v;
      for (std::size_t i = b; i < e; ++i)
        if (!std::isnan(figureOf(i, f))) v.push_back(figureOf(i, f));
      return v;
    });
    b = e;
  }
  // Several datasets: per seed the mean and the worst (max) over them, then the same statistics
  // over the seeds (e.g. MRCLAM's "mean over the five robots <= 0.16 m, none > 0.25 m"). A seed
  // counts only when every dataset's run at it is ok and has the figure.
  const std::size_t D = spec.datasets.size(), S = spec.seeds.size();
  if (D > 1 && !runs.empty()) {
    const std::size_t perDataset = (runs.back().config + 1) / D;
    for (std::size_t r = 0; r < perDataset; ++r) {
      for (const bool worst : {false, true}) {
        const SweepRun& first = runs[r * S];
        char id[32];
        std::snprintf(id, sizeof id, "%s%02zu", worst ? "max" : "mean", r);
        std::vector<std::string> row = {id};
        auto cells = configCells(first);
        cells[0] = std::string(worst ? "max" : "mean") + " over " + std::to_string(D) + " datasets";
        for (auto& c : cells) row.push_back(c);
        std::size_t ok = 0;
        for (std::size_t k = 0; k < S; ++k) {
          bool all = true;
          for (std::size_t d = 0; d < D; ++d) {
            const auto& res = results[(d * perDataset + r) * S + k];
            all = all && res && res->ok();
          }
          ok += all ? 1 : 0;
        }
        summaryRow(std::move(row), S, ok, S - ok, 0, [&](const std::string& f) {
          std::vector<double> v;
          for (std::size_t k = 0; k < S; ++k) {
            double acc = worst ? -std::numeric_limits<double>::infinity() : 0.0;
            bool all = true;
            for (std::size_t d = 0; d < D; ++d) {
              const double x = figureOf((d * perDataset + r) * S + k, f);
              all = all && !std::isnan(x);
              acc = worst ? std::max(acc, x) : acc + x;
            }
            if (all) v.push_back(worst ? acc : acc / double(D));
          }
          return v;
        });
      }
    }
  }
  return t;
}

void writeFileAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream o(tmp);
    if (!o) throw Error(tmp + ": cannot open for writing");
    o << text;
    if (!o.flush()) throw Error(tmp + ": write failed");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw Error(path + ": cannot rename the finished file into place: " + ec.message());
}

void writeCsv(const std::string& path, const SweepTable& t) {
  std::ostringstream o;
  auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t i = 0; i < cells.size(); ++i) o << (i ? "," : "") << csvField(cells[i]);
    o << "\n";
  };
  line(t.header);
  for (const auto& r : t.rows) line(r);
  writeFileAtomically(path, o.str());
}

SweepTable readCsv(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw Error(path + ": cannot open");
  SweepTable t;
  std::string line;
  for (std::size_t lineNo = 1; std::getline(f, line); ++lineNo) {
    std::vector<std::string> cells;
    std::string cur;
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted) {
        if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur += '"', ++i;
        else if (c == '"') quoted = false;
        else cur += c;
      } else if (c == '"') {
        quoted = true;
      } else if (c == ',') {
        cells.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    }
    if (quoted) throw Error(path + ":" + std::to_string(lineNo) + ": unterminated quote");
    cells.push_back(cur);
    if (lineNo == 1) {
      t.header = cells;
    } else {
      if (cells.size() != t.header.size())
        throw Error(path + ":" + std::to_string(lineNo) + ": " + std::to_string(cells.size()) +
                    " cells, the header has " + std::to_string(t.header.size()));
      t.rows.push_back(std::move(cells));
    }
  }
  if (t.header.empty()) throw Error(path + ": empty");
  return t;
}

void writeSweepTables(const SweepTables& t, const std::string& dir) {
  writeCsv((fs::path(dir) / "runs.csv").string(), t.runs);
  writeCsv((fs::path(dir) / "summary.csv").string(), t.summary);
  writeCsv((fs::path(dir) / "timings.csv").string(), t.timings);
}

std::string formatSweepSummary(const SweepSpec& spec, const SweepTables& t) {
  const auto& h = t.summary.header;
  auto col = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(h.begin(), h.end(), n) - h.begin());
  };
  std::vector<std::string> shown;
  if (!spec.figures.empty()) {
    shown = spec.figures;
  } else {
    for (const auto& c : h)
      if (c.size() > 7 && c.compare(c.size() - 7, 7, "_median") == 0) shown.push_back(c.substr(0, c.size() - 7));
  }
  std::vector<std::string> head = {"config"};
  std::vector<std::size_t> direct = {0};
  const std::size_t runsCol = col("runs");
  for (std::size_t i = 1; i < runsCol; ++i) head.push_back(h[i]), direct.push_back(i);
  head.push_back("ok/runs");
  for (const auto& f : shown) head.push_back(f + " median [p10, p90]");
  for (const auto& g : spec.goals) head.push_back(g.label());
  std::vector<std::vector<std::string>> rows;
  for (const auto& r : t.summary.rows) {
    std::vector<std::string> out;
    for (std::size_t i : direct) out.push_back(r[i]);
    out.push_back(r[col("ok")] + "/" + r[runsCol]);
    for (const auto& f : shown) {
      const std::size_t m = col(f + "_median");
      if (m >= h.size() || r[m] == "nan") {
        out.push_back("-");
        continue;
      }
      auto g4 = [](const std::string& s) { return num(std::strtod(s.c_str(), nullptr), "%.4g"); };
      out.push_back(g4(r[m]) + " [" + g4(r[col(f + "_p10")]) + ", " + g4(r[col(f + "_p90")]) + "]");
    }
    for (const auto& g : spec.goals) out.push_back(r[col("goal " + g.label())] + "/" + r[runsCol]);
    rows.push_back(std::move(out));
  }
  std::vector<std::size_t> w(head.size());
  for (std::size_t i = 0; i < head.size(); ++i) {
    w[i] = head[i].size();
    for (const auto& r : rows) w[i] = std::max(w[i], r[i].size());
  }
  std::ostringstream os;
  auto line = [&](const std::vector<std::string>& cells) {
    os << "|";
    for (std::size_t i = 0; i < cells.size(); ++i)
      os << " " << cells[i] << std::string(w[i] - cells[i].size(), ' ') << " |";
    os << "\n";
  };
  line(head);
  os << "|";
  for (std::size_t i = 0; i < head.size(); ++i) os << std::string(w[i] + 2, '-') << "|";
  os << "\n";
  for (const auto& r : rows) line(r);
  return os.str();
}

}  // namespace monoscope
