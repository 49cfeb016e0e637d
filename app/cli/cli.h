// monoscope-cli: the command registry and the small argument parser every command shares.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "monoscope/dataset.h"
#include "monoscope/params.h"

namespace monoscope::cli {

// Thrown for a malformed command line: printed with the command's usage, exit status 2.
struct UsageError : std::runtime_error {
  explicit UsageError(const std::string& m) : std::runtime_error(m) {}
};

struct OptionSpec {
  std::string name;   // without the leading "--"
  int arity = 1;      // number of values; 0 for a flag
  bool repeatable = false;
  std::string metavar;
  std::string help;
};

class Args {
 public:
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  // The values of a non-repeatable option (arity values); throws UsageError when missing.
  const std::vector<std::string>& values(const std::string& name) const;
  std::string value(const std::string& name) const { return values(name).at(0); }
  std::string valueOr(const std::string& name, const std::string& dflt) const;
  // Every value of a repeatable option, in order (e.g. all --set assignments).
  std::vector<std::string> all(const std::string& name) const;
  double number(const std::string& name, std::size_t i = 0) const;
  long long integer(const std::string& name, std::size_t i = 0) const;
  const std::vector<std::string>& positionals() const { return positionals_; }

 private:
  friend Args parseArgs(const std::vector<OptionSpec>&, const std::vector<std::string>&);
  std::map<std::string, std::vector<std::string>> values_;
  std::vector<std::string> positionals_;
};

struct Command {
  std::string name;
  std::string summary;   // one line for the command list
  std::string usage;     // "monoscope-cli motion --model fsr|rfr ..."
  std::string details;   // paragraphs after the options in --help
  std::vector<OptionSpec> options;
  std::size_t minPositionals = 0;
  std::size_t maxPositionals = 0;
  std::function<int(const Args&)> run;
};

// Registers a command at static-initialisation time (cmd_*.cpp files are linked into the
// executable directly, so their registrars are never dropped).
struct Registrar {
  explicit Registrar(Command c);
};
const std::map<std::string, Command>& commands();

Args parseArgs(const std::vector<OptionSpec>& specs, const std::vector<std::string>& argv);

// The options every command that runs an estimator takes: --params FILE, --set name=value.
std::vector<OptionSpec> paramOptions();
// Defaults, then --params FILE, then each --set in order. Throws Error / UsageError.
ParamSet paramsFromArgs(const Args& a);

// The log an estimator command runs on: --dataset PATH (--robot N sets data_robot in *p), or,
// with allowDemo, --demo (the synthetic bearing log, seeded from p); exactly one of them.
// Validates *p, opens the log and prints its warnings to stderr. Throws UsageError / Error.
std::unique_ptr<Dataset> openCommandLog(const Args& a, ParamSet* p, bool allowDemo);

void printHelp(const Command& c, std::ostream& os);

// An output file of a command: written in memory, then to the file atomically by commit()
// (AtomicFile: a temporary, fsync, rename), so that a failed or interrupted command never leaves
// a truncated file. Numbers are written with 10 significant digits. A file never committed is
// never written.
class OutputFile : public std::ostream {
 public:
  OutputFile();
  explicit OutputFile(std::string path);
  OutputFile(OutputFile&& o) noexcept;
  OutputFile& operator=(OutputFile&& o) noexcept;
  bool is_open() const { return !path_.empty(); }
  const std::string& path() const { return path_; }
  // Writes the contents; throws Error naming the file on any failure.
  void commit();

 private:
  std::stringbuf buf_;
  std::string path_;
};
OutputFile openOutput(const std::filesystem::path& p);

// --out DIR of a command that writes a folder of results. A run's folder holds only that run's
// files: a folder that does not exist is created; an empty one is used; one that holds an
// earlier run's files (it has the record file .monoscope-run) is refused unless force, which
// first deletes the files of that run; anything else (a file, a folder of other files) is
// refused. The record says "running" while the command runs and lists the files at the end.
class OutputDir {
 public:
  OutputDir(const std::filesystem::path& dir, bool force);
  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path operator/(const std::string& name) const { return dir_ / name; }
  // Lists the folder's files in the record (called at the end, also of an interrupted run).
  void finish(const std::string& status);

 private:
  std::filesystem::path dir_;
};
// The --force option of commands that take an OutputDir.
OptionSpec forceOption();

// The summary a run prints on stdout, also kept for DIR/summary.txt.
class RunSummary {
 public:
  void printf(const char* fmt, ...) __attribute__((format(printf, 2, 3)));
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

// SIGINT / SIGTERM during a run: the first asks the run to stop at the next frame boundary
// (stopSignal() becomes the signal's number), a second one ends the process at once.
// installStopHandlers() is called by the commands that honour it (localize, slam).
void installStopHandlers();
int stopSignal();
// The exit status of a run stopped by signal s: 128 + s (130 for SIGINT, 143 for SIGTERM).
inline int stoppedExitStatus(int s) { return 128 + s; }
// Ends a run: writes DIR/summary.txt (a first line "complete: N frames" or "partial: stopped by
// SIGINT after frame K of N (t = T s)", then the summary), finishes the record and returns the
// exit status (0, or 128 + the signal).
int finishRun(OutputDir& out, const RunSummary& summary, std::size_t framesDone,
              std::size_t frames, double lastTime_s);

// Writes a log time (s) with 6 decimals, whatever the stream's precision: logs stamp in Unix
// seconds (MRCLAM: 1.2e9), which 10 significant digits would cut to the whole second.
struct LogTime {
  double t_s;
};
std::ostream& operator<<(std::ostream& os, LogTime t);

}  // namespace monoscope::cli
