// Sweeps: many runs of one monoscope-cli subcommand over logs, parameter values and seeds,
// merged into one table (docs/sweeps.md).
//
//   SweepSpec spec = loadSweepSpec("eval/camera_loop.sweep.json");   // throws Error naming the field
//   std::vector<SweepRun> runs = expandSweep(spec);                   // the cross product, in order
//   ... each run executes `monoscope-cli sweep-run DIR INDEX` (app/cli/cmd_sweep.cpp), which
//   runs runs[INDEX].argv and writes DIR/runs/<id>/result.json (writeSweepResult) ...
//   SweepTables t = mergeSweep(spec, runs, DIR);                      // every result.json read
//   writeSweepTables(t, DIR);                                         // runs.csv, summary.csv
//
// The runs are the cross product datasets x parameter files x grid values x seeds (the seed
// varies fastest, so a configuration's seeds are consecutive). A configuration is a run with
// its seed left out. Figures come from what the subcommand already writes (its printed summary
// line and its output files; extractSweepFigures). Nothing here starts processes: the CLI does.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace monoscope {

// A goal a figure must meet at a run: figure <= max and/or figure >= min.
struct SweepGoal {
  std::string figure;
  std::optional<double> min, max;
  // "ate_m<=0.16", "rate>=0.9", "0.1<=x<=0.2"
  std::string label() const;
  bool met(double value) const;
};

// A log of the sweep: a path given to --dataset (MRCLAM 'PATH#robotN' allowed), explicit
// arguments (e.g. the two images of `match`), or a log the simulator writes per seed.
struct SweepDataset {
  std::string name;                     // column value in the tables; unique in the spec
  std::string path;                     // --dataset PATH (absolute after parsing)
  std::vector<std::string> args;        // or these arguments instead of --dataset
  bool simulate = false;                // or `monoscope-cli simulate` writes it
  std::vector<std::string> simulate_set;  // "name=value" given to simulate
  std::optional<long long> simulate_seed;  // fixed log seed; default: the run's seed
};

struct SweepSpec {
  static constexpr int kVersion = 1;
  std::string source;                  // file name, for messages
  std::string subcommand;              // localize, slam, odometry, match, ...
  std::vector<std::string> args;       // extra arguments of every run (e.g. "--global")
  std::vector<SweepDataset> datasets;  // at least one
  std::vector<long long> seeds;        // at least one; each run sets seed=S
  std::vector<std::string> param_files;  // alternatives (a grid axis); may be empty
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;  // name -> values (text)
  std::vector<std::pair<std::string, std::string>> set;  // fixed name=value of every run
  std::vector<SweepGoal> goals;
  std::vector<std::string> figures;  // figures shown in the printed table; empty: all
};

// Parses a spec (JSON, "format": "monoscope-sweep", "version": 1). Relative paths are taken
// from baseDir (the spec's folder). Throws Error naming the source and the field
// ("spec.json: grid.slam_particles[1]: ..."). Parameter names and values are checked against
// the parameter table.
SweepSpec parseSweepSpec(const std::string& json, const std::string& source,
                         const std::string& baseDir);
SweepSpec loadSweepSpec(const std::string& path);

struct SweepRun {
  std::size_t index = 0;
  std::string id;             // folder name under runs/: "r0007"
  std::size_t config = 0;     // configuration index (runs differing only in seed share it)
  std::string config_id;      // "c03"
  std::size_t dataset = 0;    // index into spec.datasets
  long long seed = 0;
  std::string param_file;     // "" when the spec has none
  std::vector<std::pair<std::string, std::string>> grid;  // this run's grid values
  // The --set assignments of the run, in order: spec set, grid values, seed=S.
  std::vector<std::string> sets() const;
};

std::vector<SweepRun> expandSweep(const SweepSpec& spec);

// The command line of a run after "monoscope-cli": subcommand, dataset arguments, spec args,
// --params, --set ..., and --out OUT for subcommands that write a folder. `datasetPath`
// replaces the spec's path (a simulated log's folder).
std::vector<std::string> sweepRunArgv(const SweepSpec& spec, const SweepRun& run,
                                      const std::string& datasetPath, const std::string& out);
// Whether the subcommand takes --out DIR.
bool sweepSubcommandWritesFolder(const std::string& subcommand);

// What one run left behind (DIR/runs/<id>/result.json).
struct SweepResult {
  static constexpr int kVersion = 1;
  std::size_t index = 0;
  std::string id, config_id, dataset, param_file;
  long long seed = 0;
  std::vector<std::pair<std::string, std::string>> grid;
  std::vector<std::string> command;  // argv after monoscope-cli
  std::string params_json;           // the run's parameters in full (ParamSet::toJson)
  std::string version;               // monoscope version that ran it
  int exit_status = 0;               // the subcommand's exit status; 128 + N for signal N
  std::string error;                 // empty when ok; else the last line of stderr or why
  std::map<std::string, double> figures;
  double wall_s = 0, cpu_s = 0, max_rss_mb = 0;
  bool ok() const { return exit_status == 0 && error.empty(); }
};

// Atomic (written to a temporary file, then renamed): a result.json is complete or absent.
void writeSweepResult(const std::string& path, const SweepResult& r);
// Throws Error naming the file when it is not a complete result.
SweepResult readSweepResult(const std::string& path);
// Whether path holds a result a resumed sweep skips: complete and ok.
bool sweepResultDone(const std::string& path);

// Figures of a finished run: parsed from the subcommand's stdout (its summary line) and its
// output folder (e.g. localize's frames.csv: RMSE, global lock-on). Unknown subcommands give
// none. Names carry units (docs/sweeps.md lists them).
std::map<std::string, double> extractSweepFigures(const std::string& subcommand,
                                                  const std::vector<std::string>& args,
                                                  const std::string& stdoutText,
                                                  const std::string& outDir);

// Linear-interpolation percentile (q in [0, 1]) of values (numpy's default); NaN when empty.
double sweepPercentile(std::vector<double> values, double q);

// The merged tables: every cell as text, ready for CSV and for a view.
struct SweepTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};
struct SweepTables {
  SweepTable runs;     // one row per run: parameters, status, error, figures
  // One row per configuration: median, p10, p90, min, max, goals met; with several datasets
  // then rows "meanNN" / "maxNN": per seed the mean / worst over the datasets, then the same.
  SweepTable summary;
  SweepTable timings;  // one row per run: wall, cpu, memory (apart: they differ run to run)
  std::size_t missing = 0;  // runs without a result yet
  std::size_t failed = 0;
};

// Reads DIR/runs/<id>/result.json of every run; a missing result is a row "missing", a failed
// one a row with its error.
SweepTables mergeSweep(const SweepSpec& spec, const std::vector<SweepRun>& runs,
                       const std::string& dir);
// runs.csv, summary.csv, timings.csv into dir (each written whole, then renamed).
void writeSweepTables(const SweepTables& t, const std::string& dir);
void writeCsv(const std::string& path, const SweepTable& t);
// Writes text to path + ".tmp", then renames it into place: the file is whole or absent.
// Throws Error naming the file.
void writeFileAtomically(const std::string& path, const std::string& text);
SweepTable readCsv(const std::string& path);  // throws Error naming the file and line
// The summary as an aligned text table: configuration columns, then per reported figure
// "median [p10, p90]", then each goal as "k/n".
std::string formatSweepSummary(const SweepSpec& spec, const SweepTables& t);

}  // namespace monoscope
