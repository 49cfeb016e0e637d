#include "cli.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>

#include "monoscope/atomic_file.h"
#include "monoscope/error.h"
#include "monoscope/localization.h"

namespace monoscope::cli {

namespace {
std::map<std::string, Command>& registry() {
  static std::map<std::string, Command> r;
  return r;
}
}  // namespace

Registrar::Registrar(Command c) {
  auto name = c.name;
  registry().emplace(std::move(name), std::move(c));
}

const std::map<std::string, Command>& commands() { return registry(); }

const std::vector<std::string>& Args::values(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw UsageError("missing required option --" + name);
  return it->second;
}

std::string Args::valueOr(const std::string& name, const std::string& dflt) const {
  auto it = values_.find(name);
  return it == values_.end() || it->second.empty() ? dflt : it->second[0];
}

std::vector<std::string> Args::all(const std::string& name) const {
  auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

double Args::number(const std::string& name, std::size_t i) const {
  const auto& v = values(name);
  if (i >= v.size()) throw UsageError("--" + name + " needs more values");
  char* end = nullptr;
  const double d = std::strtod(v[i].c_str(), &end);
  if (v[i].empty() || *end != '\0' || !std::isfinite(d))
    throw UsageError("--" + name + ": '" + v[i] + "' is not a finite number");
  return d;
}

long long Args::integer(const std::string& name, std::size_t i) const {
  const auto& v = values(name);
  if (i >= v.size()) throw UsageError("--" + name + " needs more values");
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(v[i].c_str(), &end, 10);
  if (v[i].empty() || *end != '\0' || errno == ERANGE)
    throw UsageError("--" + name + ": '" + v[i] + "' is not an integer");
  return n;
}

Args parseArgs(const std::vector<OptionSpec>& specs, const std::vector<std::string>& argv) {
  Args a;
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& tok = argv[i];
    if (tok.size() > 2 && tok.compare(0, 2, "--") == 0) {
      std::string name = tok.substr(2);
      std::string inlineValue;
      bool hasInline = false;
      const auto eq = name.find('=');
      if (eq != std::string::npos) {
        inlineValue = name.substr(eq + 1);
        name = name.substr(0, eq);
        hasInline = true;
      }
      const OptionSpec* spec = nullptr;
      for (const auto& s : specs)
        if (s.name == name) spec = &s;
      if (!spec) throw UsageError("unknown option --" + name);
      if (!spec->repeatable && a.values_.count(name))
        throw UsageError("--" + name + " given twice");
      auto& slot = a.values_[name];
      if (hasInline) {
        if (spec->arity != 1) throw UsageError("--" + name + " does not take '=value'");
        slot.push_back(inlineValue);
        continue;
      }
      for (int k = 0; k < spec->arity; ++k) {
        if (i + 1 >= argv.size())
          throw UsageError("--" + name + " needs " + std::to_string(spec->arity) + " value" +
                           (spec->arity > 1 ? "s" : ""));
        slot.push_back(argv[++i]);
      }
    } else {
      a.positionals_.push_back(tok);
    }
  }
  return a;
}

std::vector<OptionSpec> paramOptions() {
  return {{"params", 1, false, "FILE", "load a JSON parameter file (docs/parameters.md)"},
          {"set", 1, true, "NAME=VALUE", "override one parameter; repeatable; applied after --params"}};
}

ParamSet paramsFromArgs(const Args& a) {
  ParamSet p;
  if (a.has("params")) p.load(a.value("params"));
  for (const auto& s : a.all("set")) {
    std::string why;
    if (!p.applyOverride(s, &why)) throw UsageError("--set " + s + ": " + why);
  }
  std::string why;
  if (!p.validate(&why)) throw UsageError(why);
  return p;
}

std::unique_ptr<Dataset> openCommandLog(const Args& a, ParamSet* p, bool allowDemo) {
  if (!allowDemo && !a.has("dataset")) throw UsageError("--dataset PATH is required");
  if (allowDemo && a.has("dataset") == a.has("demo"))
    throw UsageError("give exactly one of --dataset, --demo");
  if (a.has("robot")) {
    std::string why;
    if (!p->set("data_robot", static_cast<double>(a.integer("robot")), &why))
      throw UsageError("--robot: " + why);
  }
  std::string why;
  if (!p->validate(&why)) throw Error(why);
  std::unique_ptr<Dataset> d;
  if (a.has("dataset")) {
    d = openDataset(a.value("dataset"), DatasetOptions::fromParams(*p));
  } else {
    SyntheticLogOptions so;
    so.seed = p->seed();
    d = makeSyntheticBearingLog(so);
  }
  for (const auto& w : d->warnings()) std::cerr << "warning: " << w << "\n";
  return d;
}

void printHelp(const Command& c, std::ostream& os) {
  os << "usage: " << c.usage << "\n\n" << c.summary << "\n";
  if (!c.options.empty()) {
    os << "\noptions:\n";
    for (const auto& o : c.options) {
      std::string head = "  --" + o.name + (o.metavar.empty() ? "" : " " + o.metavar);
      os << std::left << std::setw(30) << head << " " << o.help << "\n";
    }
    os << std::left << std::setw(30) << "  --help" << " show this help\n";
  }
  if (!c.details.empty()) os << "\n" << c.details << "\n";
}

OutputFile::OutputFile() : std::ostream(nullptr) { rdbuf(&buf_); }

OutputFile::OutputFile(std::string path) : std::ostream(nullptr), path_(std::move(path)) {
  rdbuf(&buf_);
  precision(10);
}

OutputFile::OutputFile(OutputFile&& o) noexcept
    : std::ostream(std::move(o)), buf_(std::move(o.buf_)), path_(std::move(o.path_)) {
  set_rdbuf(&buf_);
  o.path_.clear();
}

OutputFile& OutputFile::operator=(OutputFile&& o) noexcept {
  std::ostream::operator=(std::move(o));
  buf_ = std::move(o.buf_);
  path_ = std::move(o.path_);
  set_rdbuf(&buf_);
  o.path_.clear();
  return *this;
}

void OutputFile::commit() {
  if (path_.empty()) return;
  if (!*this) throw Error(path_ + ": formatting the output failed");
  writeFileAtomic(path_, buf_.str());
}

OutputFile openOutput(const std::filesystem::path& p) { return OutputFile(p.string()); }

namespace {

namespace fs = std::filesystem;
constexpr const char* kRunRecord = ".monoscope-run";

// The files (not folders) directly in dir, by name.
std::vector<std::string> filesIn(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

OutputDir::OutputDir(const fs::path& dir, bool force) : dir_(dir) {
  std::error_code ec;
  const fs::file_status st = fs::status(dir, ec);
  if (fs::exists(st) && !fs::is_directory(st))
    throw Error(dir.string() + ": --out names a file, not a folder; give a folder (it is created "
                               "when missing)");
  if (!fs::exists(st)) {
    fs::create_directories(dir, ec);
    if (ec) throw Error(dir.string() + ": cannot create the output folder: " + ec.message());
  } else {
    const std::vector<std::string> names = filesIn(dir);
    if (!names.empty()) {
      const bool earlierRun = std::find(names.begin(), names.end(), kRunRecord) != names.end();
      if (!earlierRun)
        throw Error(dir.string() + ": the output folder is not empty and holds no earlier run of "
                                   "monoscope-cli (e.g. '" + names.front() +
                    "'); choose an empty or a new folder");
      if (!force)
        throw Error(dir.string() + ": the output folder holds an earlier run (" +
                    std::to_string(names.size() - 1) +
                    " files); give --force to replace it, or choose a new folder");
      // The record lists the earlier run's files; a run that died before listing them ("running")
      // owns everything in its folder, which was empty when it began.
      std::ifstream rec(dir / kRunRecord);
      std::string line;
      std::vector<std::string> listed;
      bool running = false;
      while (std::getline(rec, line)) {
        if (line == "status running") running = true;
        if (line.rfind("file ", 0) == 0) listed.push_back(line.substr(5));
      }
      for (const auto& n : names) {
        if (n == kRunRecord) continue;
        const bool ours = running || std::find(listed.begin(), listed.end(), n) != listed.end();
        if (!ours)
          throw Error(dir.string() + ": '" + n + "' was not written by the earlier run; --force "
                                     "only replaces a run's own files: move it, or choose a new "
                                     "folder");
        if (fs::is_directory(dir / n))
          throw Error((dir / n).string() + ": a folder inside an earlier run's output; remove it "
                                           "or choose a new folder");
      }
      for (const auto& n : names)
        if (n != kRunRecord && !fs::remove(dir / n, ec))
          throw Error((dir / n).string() + ": cannot remove the earlier run's file: " + ec.message());
    }
  }
  writeFileAtomic((dir_ / kRunRecord).string(),
                  "# monoscope-cli output folder: the run that wrote it (see --force)\n"
                  "status running\n");
}

void OutputDir::finish(const std::string& status) {
  std::string text = "# monoscope-cli output folder: the run that wrote it (see --force)\nstatus " +
                     status + "\n";
  for (const auto& n : filesIn(dir_))
    if (n != kRunRecord) text += "file " + n + "\n";
  writeFileAtomic((dir_ / kRunRecord).string(), text);
}

OptionSpec forceOption() {
  return {"force", 0, false, "",
          "replace an earlier run in the --out folder (only that run's own files)"};
}

void RunSummary::printf(const char* fmt, ...) {
  char small[1024];
  va_list ap;
  va_start(ap, fmt);
  va_list ap2;
  va_copy(ap2, ap);
  const int n = std::vsnprintf(small, sizeof small, fmt, ap);
  va_end(ap);
  std::string piece;
  if (n >= 0 && static_cast<std::size_t>(n) < sizeof small) {
    piece.assign(small, static_cast<std::size_t>(n));
  } else if (n >= 0) {
    piece.resize(static_cast<std::size_t>(n) + 1);
    std::vsnprintf(piece.data(), piece.size(), fmt, ap2);
    piece.resize(static_cast<std::size_t>(n));
  }
  va_end(ap2);
  std::fputs(piece.c_str(), stdout);
  text_ += piece;
}

namespace {
volatile std::sig_atomic_t g_stop = 0;

extern "C" void onStopSignal(int s) {
  if (g_stop) {
    // The second one: at once, with the signal's own status.
    std::signal(s, SIG_DFL);
    std::raise(s);
    return;
  }
  g_stop = s;
  static const char msg[] =
      "\nmonoscope-cli: stopping at the next frame boundary (again to stop at once)\n";
  const ssize_t w = ::write(2, msg, sizeof msg - 1);
  (void)w;
}
}  // namespace

void installStopHandlers() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

int stopSignal() { return g_stop; }

int finishRun(OutputDir& out, const RunSummary& summary, std::size_t framesDone,
              std::size_t frames, double lastTime_s) {
  std::string status;
  const int s = stopSignal();
  // A signal during the last frame (e.g. its end-of-run refinement) leaves a complete run; the
  // exit status still says a signal came.
  if (s && framesDone < frames) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "partial: stopped by %s after frame %zu of %zu (t = %.6f s)",
                  s == SIGINT ? "SIGINT" : s == SIGTERM ? "SIGTERM" : "a signal", framesDone,
                  frames, lastTime_s);
    status = buf;
    std::fprintf(stdout, "%s\n", buf);
  } else {
    status = "complete: " + std::to_string(framesDone) + " frames";
  }
  writeFileAtomic((out / "summary.txt").string(), status + "\n" + summary.text());
  out.finish(s && framesDone < frames ? "partial" : "complete");
  if (std::fflush(stdout) != 0) throw Error("cannot write to standard output");
  return s ? stoppedExitStatus(s) : 0;
}

std::ostream& operator<<(std::ostream& os, LogTime t) {
  const std::ios::fmtflags flags = os.flags();
  const std::streamsize prec = os.precision();
  os << std::fixed << std::setprecision(6) << t.t_s;
  os.flags(flags);
  os.precision(prec);
  return os;
}

}  // namespace monoscope::cli
