#include "cli.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>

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

std::ofstream openOutput(const std::filesystem::path& p) {
  std::ofstream f(p);
  if (!f) throw Error(p.string() + ": cannot open for writing");
  f.precision(10);
  return f;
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
