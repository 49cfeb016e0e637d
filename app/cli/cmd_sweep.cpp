// monoscope-cli sweep, sweep-run, sweep-report: many runs of one subcommand over logs,
// parameter values and seeds, handed to GNU parallel, Slurm or run one after another, merged
// into one table (docs/sweeps.md; the spec, the runs and the merge are core's sweep.h).
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli.h"
#include "monoscope/error.h"
#include "monoscope/params.h"
#include "monoscope/sweep.h"

extern char** environ;

#ifndef MONOSCOPE_VERSION
#define MONOSCOPE_VERSION "unknown"
#endif

namespace monoscope::cli {
namespace {

namespace fs = std::filesystem;

std::string selfPath() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find the monoscope-cli executable (/proc/self/exe): " + ec.message());
  return p.string();
}

std::string readText(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void writeText(const fs::path& p, const std::string& text) { writeFileAtomically(p.string(), text); }

// Single quotes for a POSIX shell.
std::string shellQuote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789_-./=:#,+@%") == std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string joinCommand(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) s += (s.empty() ? "" : " ") + shellQuote(a);
  return s;
}

struct ProcessResult {
  int status = 0;  // exit status, or 128 + signal
  double wall_s = 0, cpu_s = 0, max_rss_mb = 0;
};

// Runs argv[0] (searched on PATH) with stdout and stderr to files ("" = inherited).
ProcessResult runProcess(const std::vector<std::string>& argv, const std::string& outPath,
                         const std::string& errPath) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (!outPath.empty())
    posix_spawn_file_actions_addopen(&fa, 1, outPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (!errPath.empty())
    posix_spawn_file_actions_addopen(&fa, 2, errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> cargv;
  for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, cargv[0], &fa, nullptr, cargv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw Error("cannot start '" + argv[0] + "': " + std::strerror(rc));
  int st = 0;
  struct rusage ru {};
  while (wait4(pid, &st, 0, &ru) < 0)
    if (errno != EINTR) throw Error("waiting for '" + argv[0] + "': " + std::strerror(errno));
  ProcessResult r;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpu_s = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
            1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  r.max_rss_mb = double(ru.ru_maxrss) / 1024.0;
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
  return r;
}

// The last line a failed process wrote to stderr (progress lines end in '\r').
std::string lastLine(const std::string& text) {
  std::string last, cur;
  for (char c : text) {
    if (c == '\n' || c == '\r') {
      if (!cur.empty()) last = cur;
      cur.clear();
    } else {
      cur += c;
    }
  }
  return cur.empty() ? last : cur;
}

// The error a failed subcommand printed: its last "monoscope-cli SUB: ..." line (main.cpp
// prints usage lines after it), else the last line.
std::string errorLine(const std::string& text, const std::string& sub) {
  const std::string head = "monoscope-cli " + sub + ": ";
  std::string found;
  std::size_t b = 0;
  while (b < text.size()) {
    std::size_t e = text.find_first_of("\r\n", b);
    if (e == std::string::npos) e = text.size();
    if (text.compare(b, head.size(), head) == 0) found = text.substr(b, e - b);
    b = e + 1;
  }
  return found.empty() ? lastLine(text) : found;
}

// A sweep folder: DIR/spec.json (the spec as given), DIR/spec_dir.txt (the folder its
// relative paths are taken from), DIR/runs/<id>/, DIR/logs/ (simulated logs).
struct Plan {
  fs::path dir;
  SweepSpec spec;
  std::vector<SweepRun> runs;
};

Plan loadPlan(const fs::path& dir) {
  const fs::path specPath = dir / "spec.json";
  if (!fs::exists(specPath))
    throw Error(dir.string() + ": not a sweep folder (no spec.json; 'monoscope-cli sweep' makes one)");
  std::string base = readText(dir / "spec_dir.txt");
  while (!base.empty() && (base.back() == '\n' || base.back() == '\r')) base.pop_back();
  Plan p;
  p.dir = dir;
  p.spec = parseSweepSpec(readText(specPath), specPath.string(), base);
  p.runs = expandSweep(p.spec);
  return p;
}

// What makes the runs of a plan: each run's dataset, its simulated log's settings and command.
std::string planKey(const Plan& p) {
  std::string k;
  for (const auto& r : p.runs) {
    const SweepDataset& d = p.spec.datasets[r.dataset];
    k += r.id + " " + d.name + " " + joinCommand(d.simulate_set) +
         (d.simulate_seed ? " seed " + std::to_string(*d.simulate_seed) : std::string()) + " | " +
         joinCommand(sweepRunArgv(p.spec, r, "", "")) + "\n";
  }
  return k;
}

fs::path resultPath(const Plan& p, const SweepRun& r) { return p.dir / "runs" / r.id / "result.json"; }

// A simulated log, written once per (dataset, log seed) into DIR/logs: simulated into a
// temporary folder of this run, then renamed into place (two runs may race; both write the
// same files, the first rename wins).
std::string ensureSimulatedLog(const Plan& p, const SweepRun& r, const fs::path& runDir) {
  const SweepDataset& d = p.spec.datasets[r.dataset];
  const long long seed = d.simulate_seed ? *d.simulate_seed : r.seed;
  const fs::path log = p.dir / "logs" / (d.name + "-seed" + std::to_string(seed));
  if (fs::exists(log / "manifest.txt")) return log.string();
  fs::create_directories(log.parent_path());
  const fs::path tmp = log.string() + ".tmp-" + r.id;
  fs::remove_all(tmp);
  std::vector<std::string> argv = {selfPath(), "simulate", "--out", tmp.string(), "--set",
                                   "seed=" + std::to_string(seed)};
  for (const auto& s : d.simulate_set) argv.insert(argv.end(), {"--set", s});
  const ProcessResult pr = runProcess(argv, (runDir / "simulate.out").string(),
                                      (runDir / "simulate.log").string());
  if (pr.status != 0)
    throw Error("simulating " + d.name + " (seed " + std::to_string(seed) + ") failed: " +
                lastLine(readText(runDir / "simulate.log")));
  std::error_code ec;
  fs::rename(tmp, log, ec);
  if (ec) fs::remove_all(tmp);  // another run put the same log in place first
  if (!fs::exists(log / "manifest.txt")) throw Error(log.string() + ": simulated log missing");
  return log.string();
}

int runOne(const Plan& p, std::size_t index) {
  if (index >= p.runs.size())
    throw UsageError("run index " + std::to_string(index) + " out of range (the sweep has " +
                     std::to_string(p.runs.size()) + " runs)");
  const SweepRun& r = p.runs[index];
  const fs::path runDir = p.dir / "runs" / r.id;
  if (sweepResultDone(resultPath(p, r).string())) {
    std::cerr << r.id << " done before, skipped\n";
    return 0;
  }
  fs::create_directories(runDir);
  fs::remove_all(runDir / "out");  // left by a run that was stopped
  SweepResult res;
  res.index = r.index;
  res.id = r.id;
  res.config_id = r.config_id;
  res.dataset = p.spec.datasets[r.dataset].name;
  res.seed = r.seed;
  res.param_file = r.param_file;
  res.grid = r.grid;
  res.version = MONOSCOPE_VERSION;
  try {
    // The parameters in full, as the subcommand will build them.
    ParamSet ps;
    if (!r.param_file.empty()) ps.load(r.param_file);
    std::string why;
    for (const auto& [n, v] : p.spec.set)
      if (!ps.applyOverride(n + "=" + v, &why)) throw Error(why);
    for (const auto& s : r.sets())
      if (!ps.applyOverride(s, &why)) throw Error(why);
    res.params_json = ps.toJson();
    writeText(runDir / "params.json", res.params_json);
    const SweepDataset& d = p.spec.datasets[r.dataset];
    const std::string data = d.simulate ? ensureSimulatedLog(p, r, runDir) : std::string();
    res.command = sweepRunArgv(p.spec, r, data, (runDir / "out").string());
    std::vector<std::string> argv = {selfPath()};
    argv.insert(argv.end(), res.command.begin(), res.command.end());
    const ProcessResult pr =
        runProcess(argv, (runDir / "stdout.txt").string(), (runDir / "log.txt").string());
    res.exit_status = pr.status;
    res.wall_s = pr.wall_s;
    res.cpu_s = pr.cpu_s;
    res.max_rss_mb = pr.max_rss_mb;
    if (pr.status != 0) {
      res.error = errorLine(readText(runDir / "log.txt"), p.spec.subcommand);
      if (res.error.empty()) res.error = "exit status " + std::to_string(pr.status);
    } else {
      res.figures = extractSweepFigures(p.spec.subcommand, p.spec.args,
                                        readText(runDir / "stdout.txt"), (runDir / "out").string());
    }
  } catch (const Error& e) {
    res.error = e.what();
    if (res.exit_status == 0) res.exit_status = 1;
  }
  writeSweepResult(resultPath(p, r).string(), res);
  std::cerr << r.id << " " << (res.ok() ? "ok" : "failed: " + res.error) << " (" << res.wall_s
            << " s)\n";
  return res.ok() ? 0 : 1;
}

// Merges, writes the tables and prints the summary; returns the number of runs not ok.
std::size_t mergeAndPrint(const Plan& p) {
  const SweepTables t = mergeSweep(p.spec, p.runs, p.dir.string());
  writeSweepTables(t, p.dir.string());
  std::cout << formatSweepSummary(p.spec, t);
  std::cout << p.runs.size() << " runs: " << p.runs.size() - t.failed - t.missing << " ok, "
            << t.failed << " failed, " << t.missing << " missing (tables: " << (p.dir / "runs.csv").string()
            << ", " << (p.dir / "summary.csv").string() << ")\n";
  return t.failed + t.missing;
}

std::string slurmArrayScript(const Plan& p, const std::string& cli, long long jobs) {
  std::ostringstream s;
  const std::string dir = fs::absolute(p.dir).string();
  s << "#!/bin/bash\n"
    << "# monoscope sweep " << dir << ": one array task per run (written by monoscope-cli sweep)\n"
    << "#SBATCH --job-name=monoscope-sweep\n"
    << "#SBATCH --array=0-" << p.runs.size() - 1 << (jobs > 0 ? "%" + std::to_string(jobs) : "") << "\n"
    << "#SBATCH --cpus-per-task=1\n"
    << "#SBATCH --output=" << dir << "/slurm/run_%a.out\n"
    << "case \"$SLURM_ARRAY_TASK_ID\" in\n";
  for (const auto& r : p.runs)
    s << "  " << r.index << ") exec " << shellQuote(cli) << " sweep-run " << shellQuote(dir) << " "
      << r.index << " ;;\n";
  s << "esac\necho \"no run $SLURM_ARRAY_TASK_ID\" >&2\nexit 2\n";
  return s.str();
}

std::string slurmMergeScript(const Plan& p, const std::string& cli) {
  const std::string dir = fs::absolute(p.dir).string();
  return "#!/bin/bash\n# monoscope sweep " + dir + ": the merge, after every array task (afterany)\n" +
         "#SBATCH --job-name=monoscope-sweep-merge\n#SBATCH --output=" + dir +
         "/slurm/merge.out\nexec " + shellQuote(cli) + " sweep-report " + shellQuote(dir) +
         " --no-plots\n";
}

// sbatch --parsable prints "JOBID" or "JOBID;CLUSTER".
std::string sbatch(const std::vector<std::string>& args, const fs::path& slurmDir) {
  std::vector<std::string> argv = {"sbatch", "--parsable"};
  argv.insert(argv.end(), args.begin(), args.end());
  const fs::path out = slurmDir / "sbatch.out", err = slurmDir / "sbatch.err";
  const ProcessResult pr = runProcess(argv, out.string(), err.string());
  if (pr.status != 0)
    throw Error("sbatch failed (" + joinCommand(argv) + "): " + lastLine(readText(err)));
  std::string id = lastLine(readText(out));
  return id.substr(0, id.find(';'));
}

int runSweep(const Args& a) {
  const std::string engine = a.valueOr("engine", "parallel");
  if (engine != "local" && engine != "parallel" && engine != "slurm")
    throw UsageError("--engine must be local, parallel or slurm");
  if (!a.has("out")) throw UsageError("--out DIR is required");
  const long long jobs = a.has("jobs") ? a.integer("jobs") : 0;
  if (a.has("jobs") && (jobs < 1 || jobs > 100000)) throw UsageError("--jobs must be in [1, 100000]");
  const bool dry = a.has("dry-run");
  const fs::path specPath = a.positionals().at(0);
  const SweepSpec spec = loadSweepSpec(specPath.string());  // errors before touching DIR
  const fs::path dir = fs::absolute(a.value("out"));
  const std::string specText = readText(specPath);
  const std::string base = fs::absolute(specPath).parent_path().lexically_normal().string() + "\n";
  fs::create_directories(dir);
  if (fs::exists(dir / "spec.json")) {
    // The same runs (a comment, goals or reported figures may change): resume, with the new
    // spec for the merge. Other runs: refused.
    if (readText(dir / "spec.json") != specText || readText(dir / "spec_dir.txt") != base) {
      if (planKey(loadPlan(dir)) != planKey(Plan{dir, spec, expandSweep(spec)}))
        throw Error(dir.string() + ": holds another sweep (its spec.json has other runs than " +
                    specPath.string() + "); give another --out");
      writeText(dir / "spec_dir.txt", base);
      writeText(dir / "spec.json", specText);
    }
  } else {
    writeText(dir / "spec_dir.txt", base);
    writeText(dir / "spec.json", specText);
  }
  const Plan p = loadPlan(dir);
  std::vector<std::size_t> pending;
  for (const auto& r : p.runs)
    if (!sweepResultDone(resultPath(p, r).string())) pending.push_back(r.index);
  const std::size_t configs = p.runs.empty() ? 0 : p.runs.back().config + 1;
  std::cerr << "sweep: " << p.runs.size() << " runs (" << configs << " configurations x "
            << spec.seeds.size() << " seeds), " << p.runs.size() - pending.size() << " done, "
            << pending.size() << " to run\n";
  const std::string cli = selfPath();

  if (engine == "slurm") {
    const fs::path sd = dir / "slurm";
    fs::create_directories(sd);
    writeText(sd / "array.sh", slurmArrayScript(p, cli, jobs));
    writeText(sd / "merge.sh", slurmMergeScript(p, cli));
    std::cout << "wrote " << (sd / "array.sh").string() << " (" << p.runs.size()
              << " array tasks) and " << (sd / "merge.sh").string() << "\n";
    if (dry) {
      std::cout << "dry run: sbatch " << (sd / "array.sh").string()
                << "; sbatch --dependency=afterany:JOBID " << (sd / "merge.sh").string() << "\n";
      return 0;
    }
    const std::string arrayId = sbatch({(sd / "array.sh").string()}, sd);
    const std::string mergeId =
        sbatch({"--dependency=afterany:" + arrayId, (sd / "merge.sh").string()}, sd);
    writeText(sd / "jobs.txt", "array " + arrayId + "\nmerge " + mergeId + "\n");
    std::cout << "submitted array job " << arrayId << " and merge job " << mergeId
              << " (tables in " << dir.string() << " when it ends)\n";
    return 0;
  }

  if (engine == "parallel") {
    std::string list;
    for (std::size_t i : pending) list += std::to_string(i) + "\n";
    writeText(dir / "pending.txt", list);
    std::vector<std::string> argv = {"parallel", "--will-cite", "--joblog",
                                     (dir / "joblog.txt").string()};
    if (jobs > 0) argv.insert(argv.end(), {"--jobs", std::to_string(jobs)});
    argv.insert(argv.end(), {"--arg-file", (dir / "pending.txt").string(), cli, "sweep-run",
                             dir.string()});
    if (dry) {
      std::cout << joinCommand(argv) << "\n";
      return 0;
    }
    if (!pending.empty()) {
      ProcessResult pr;
      try {
        pr = runProcess(argv, "", "");
      } catch (const Error& e) {
        throw Error(std::string(e.what()) + " (GNU parallel: apt install parallel; or --engine local)");
      }
      if (pr.status == 127 || pr.status >= 255)
        throw Error("GNU parallel did not run (status " + std::to_string(pr.status) +
                    "); install it (apt install parallel) or use --engine local");
    }
  } else {
    for (std::size_t i : pending) {
      std::vector<std::string> argv = {cli, "sweep-run", dir.string(), std::to_string(i)};
      if (dry) {
        std::cout << joinCommand(argv) << "\n";
        continue;
      }
      runProcess(argv, "", "");
    }
    if (dry) return 0;
  }
  const std::size_t bad = mergeAndPrint(p);
  return bad ? 1 : 0;
}

int runSweepRun(const Args& a) {
  const Plan p = loadPlan(a.positionals().at(0));
  const std::string& s = a.positionals().at(1);
  char* end = nullptr;
  const unsigned long long i = std::strtoull(s.c_str(), &end, 10);
  if (s.empty() || *end) throw UsageError("INDEX must be a run index, not '" + s + "'");
  return runOne(p, static_cast<std::size_t>(i));
}

// Box plots with Debian's python3-matplotlib (the system interpreter /usr/bin/python3, which has
// it; a python3 earlier on PATH may not): one PNG per figure, one box per configuration.
const char* kBoxPlots = R"PY(
import csv, sys, os
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
d = sys.argv[1]; out = os.path.join(d, "report")
rows = list(csv.DictReader(open(os.path.join(d, "runs.csv"))))
head = next(csv.reader(open(os.path.join(d, "runs.csv"))))
figs = head[head.index("error") + 1:]
conf_cols = head[2:head.index("seed")]
configs = []
for r in rows:
    if r["config"] not in configs: configs.append(r["config"])
label = {}
for r in rows:
    label[r["config"]] = r["config"] + "\n" + "\n".join(f"{c}={r[c]}" for c in conf_cols)
for f in figs:
    data = []
    for c in configs:
        v = [float(r[f]) for r in rows if r["config"] == c and r["status"] == "ok" and r[f] not in ("", "nan")]
        data.append(v)
    if not any(data): continue
    fig, ax = plt.subplots(figsize=(max(4, 1.2 * len(configs) + 2), 4.5))
    ax.boxplot(data, whis=(10, 90), showfliers=True)
    ax.set_xticks(range(1, len(configs) + 1))
    ax.set_xticklabels([label[c] for c in configs], fontsize=7)
    ax.set_ylabel(f); ax.set_title(f"{f} per configuration (box: quartiles, whiskers: p10-p90)", fontsize=9)
    fig.tight_layout(); fig.savefig(os.path.join(out, f + ".png"), dpi=100); plt.close(fig)
    print(os.path.join(out, f + ".png"))
)PY";

int runSweepReport(const Args& a) {
  const Plan p = loadPlan(a.positionals().at(0));
  const std::size_t bad = mergeAndPrint(p);
  if (!a.has("no-plots")) {
    const fs::path rd = p.dir / "report";
    fs::create_directories(rd);
    writeText(rd / "boxplots.py", kBoxPlots);
    const char* py = std::getenv("MONOSCOPE_PYTHON");
    const std::vector<std::string> argv = {py && *py ? py : "/usr/bin/python3",
                                           (rd / "boxplots.py").string(), p.dir.string()};
    const ProcessResult pr = runProcess(argv, "", (rd / "boxplots.log").string());
    if (pr.status != 0)
      throw Error("box plots failed (" + joinCommand(argv) + "; Debian's python3-matplotlib is "
                  "needed): " + lastLine(readText(rd / "boxplots.log")));
  }
  return bad ? 1 : 0;
}

// The three commands (Command's fields in order: name, summary, usage, details, options,
// min/max positionals, run).
const Registrar reg1{Command{
    "sweep", "run a subcommand over logs, parameter values and seeds; merge into one table",
    "monoscope-cli sweep SPEC.json --engine local|parallel|slurm [--jobs N] [--dry-run] --out DIR",
    "The spec (docs/sweeps.md) names the subcommand, the logs, the seeds, a grid of parameter\n"
    "values and/or parameter files and fixed values; the runs are the cross product. Each run\n"
    "is one process ('monoscope-cli sweep-run DIR INDEX', which runs the subcommand) with its\n"
    "folder DIR/runs/rNNNN: params.json, stdout.txt, log.txt (stderr), out/ and result.json\n"
    "(dataset, parameters in full, seed, version, figures, timings, exit status). Runs with a\n"
    "complete, successful result.json are skipped, so a stopped sweep resumes.\n"
    "Engines: parallel = one GNU parallel invocation (job log DIR/joblog.txt; --jobs caps\n"
    "concurrency, default one job per core); local = one run after another; slurm = writes\n"
    "DIR/slurm/array.sh (an array job, one line per run index, --jobs throttles) and merge.sh\n"
    "(afterany) and submits both with sbatch unless --dry-run. With local and parallel the\n"
    "merge follows: DIR/runs.csv (a row per run), DIR/summary.csv (a row per configuration:\n"
    "median, 10th/90th percentile, min, max, seeds meeting each goal), DIR/timings.csv, and\n"
    "the summary printed as a table. Exit status 1 when a run failed or is missing.",
    {{"engine", 1, false, "local|parallel|slurm", "how to run (default parallel)"},
     {"jobs", 1, false, "N", "at most N runs at once"},
     {"dry-run", 0, false, "", "write the plan and print the commands; run nothing"},
     {"out", 1, false, "DIR", "the sweep folder (created; reused to resume)"}},
    1, 1, runSweep}};
const Registrar reg2{Command{
    "sweep-run", "run one run of a sweep folder (what the engines call)",
    "monoscope-cli sweep-run DIR INDEX",
    "Runs run INDEX of the sweep in DIR and writes its result.json; skips it when done.", {}, 2, 2,
    runSweepRun}};
const Registrar reg3{Command{
    "sweep-report", "re-merge a sweep folder's results; box plots per configuration (PNG)",
    "monoscope-cli sweep-report DIR [--no-plots]",
    "Reads every DIR/runs/*/result.json, writes runs.csv, summary.csv and timings.csv, prints\n"
    "the summary (a Markdown table, as docs/sweeps.md pastes it) and draws\n"
    "DIR/report/FIGURE.png: one box per configuration (quartiles, whiskers at the 10th and 90th\n"
    "percentile), with Debian's python3-matplotlib through /usr/bin/python3 (MONOSCOPE_PYTHON\n"
    "overrides).",
    {{"no-plots", 0, false, "", "only merge and print"}}, 1, 1, runSweepReport}};

}  // namespace
}  // namespace monoscope::cli
