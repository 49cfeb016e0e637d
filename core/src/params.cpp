#include "monoscope/params.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "monoscope/atomic_file.h"
#include "monoscope/error.h"

namespace monoscope {

namespace {

std::string formatNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream os;
  os << std::setprecision(17) << v;
  // Prefer the shortest text that round-trips.
  for (int p = 1; p <= 17; ++p) {
    std::ostringstream t;
    t << std::setprecision(p) << v;
    if (std::strtod(t.str().c_str(), nullptr) == v) return t.str();
  }
  return os.str();
}

std::vector<std::string> splitChoices(const char* text) {
  std::vector<std::string> out;
  std::string cur;
  for (const char* c = text; *c; ++c) {
    if (*c == '|') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += *c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

}  // namespace

// ---------------------------------------------------------------- ParamDef

ParamDef ParamDef::real(const char* name, double def, double lo, double hi, const char* unit,
                        const char* help) {
  ParamDef d;
  d.name = name;
  d.kind = ParamKind::Real;
  d.defaultValue = def;
  d.min = lo;
  d.max = hi;
  d.unit = unit;
  d.help = help;
  return d;
}

ParamDef ParamDef::integer(const char* name, long long def, long long lo, long long hi,
                           const char* unit, const char* help) {
  ParamDef d = real(name, static_cast<double>(def), static_cast<double>(lo),
                    static_cast<double>(hi), unit, help);
  d.kind = ParamKind::Integer;
  return d;
}

ParamDef ParamDef::boolean(const char* name, bool def, const char* help) {
  ParamDef d = real(name, def ? 1.0 : 0.0, 0.0, 1.0, "", help);
  d.kind = ParamKind::Boolean;
  return d;
}

ParamDef ParamDef::choice(const char* name, const char* def, const char* choices,
                          const char* help) {
  ParamDef d;
  d.name = name;
  d.kind = ParamKind::Choice;
  d.choices = splitChoices(choices);
  d.help = help;
  d.defaultValue = -1;
  for (std::size_t i = 0; i < d.choices.size(); ++i)
    if (d.choices[i] == def) d.defaultValue = static_cast<double>(i);
  if (d.defaultValue < 0)
    throw Error(std::string("parameter '") + name + "': default '" + def +
                "' is not one of " + choices);
  d.min = 0;
  d.max = static_cast<double>(d.choices.size() - 1);
  return d;
}

std::string ParamDef::ruleText() const {
  switch (kind) {
    case ParamKind::Real:
      return "a finite number in [" + formatNumber(min) + ", " + formatNumber(max) + "]" +
             (unit.empty() ? "" : " " + unit);
    case ParamKind::Integer:
      return "an integer in [" + formatNumber(min) + ", " + formatNumber(max) + "]" +
             (unit.empty() ? "" : " " + unit);
    case ParamKind::Boolean:
      return "true or false";
    case ParamKind::Choice: {
      std::string s = "one of ";
      for (std::size_t i = 0; i < choices.size(); ++i) s += (i ? "|" : "") + choices[i];
      return s;
    }
  }
  return "";
}

bool ParamDef::validate(double v, std::string* why) const {
  bool ok = std::isfinite(v) && v >= min && v <= max;
  if (ok && kind != ParamKind::Real) ok = (v == std::floor(v));
  if (!ok && why)
    *why = "parameter '" + name + "' = " + formatNumber(v) + ": must be " + ruleText();
  return ok;
}

bool ParamDef::parse(const std::string& textIn, double* v, std::string* why) const {
  const std::string text = trim(textIn);
  auto fail = [&](const std::string& what) {
    if (why) *why = "parameter '" + name + "' = '" + text + "': " + what + "; must be " + ruleText();
    return false;
  };
  switch (kind) {
    case ParamKind::Boolean: {
      const std::string t = lower(text);
      if (t == "true" || t == "on" || t == "yes" || t == "1") *v = 1.0;
      else if (t == "false" || t == "off" || t == "no" || t == "0") *v = 0.0;
      else return fail("not a boolean");
      return true;
    }
    case ParamKind::Choice: {
      for (std::size_t i = 0; i < choices.size(); ++i)
        if (choices[i] == text) {
          *v = static_cast<double>(i);
          return true;
        }
      return fail("not a known choice");
    }
    case ParamKind::Real:
    case ParamKind::Integer: {
      if (text.empty()) return fail("empty");
      char* end = nullptr;
      errno = 0;
      const double d = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || *end != '\0') return fail("not a number");
      if (!validate(d, why)) return false;
      *v = d;
      return true;
    }
  }
  return false;
}

std::string ParamDef::format(double v) const {
  switch (kind) {
    case ParamKind::Boolean:
      return v != 0.0 ? "true" : "false";
    case ParamKind::Choice: {
      const auto i = static_cast<std::size_t>(v);
      return i < choices.size() ? choices[i] : "?";
    }
    case ParamKind::Integer:
      return formatNumber(std::round(v));
    case ParamKind::Real:
      return formatNumber(v);
  }
  return "";
}

namespace detail {

bool checkField(const char* name, double value, std::string* why) {
  const ParamDef* d = ParamTable::global().find(name);
  if (!d) throw Error(std::string("no parameter named '") + name + "'");
  return d->validate(value, why);
}

bool checkChoiceField(const char* name, const std::string& value, std::string* why) {
  const ParamDef* d = ParamTable::global().find(name);
  if (!d) throw Error(std::string("no parameter named '") + name + "'");
  double v;
  return d->parse(value, &v, why);
}

std::vector<ParamDef> withGroup(std::vector<ParamDef> defs, const char* group) {
  for (auto& d : defs) d.group = group;
  return defs;
}

}  // namespace detail

// ---------------------------------------------------------------- ParamTable

ParamTable::ParamTable(std::vector<ParamModule> modules) : modules_(std::move(modules)) {
  for (auto& m : modules_) {
    for (auto& d : m.defs) {
      d.group = m.group;
      if (indexOf(d.name) >= 0) throw Error("parameter '" + d.name + "' is defined twice");
      std::string why;
      if (!d.validate(d.defaultValue, &why)) throw Error("bad default: " + why);
      defs_.push_back(d);
    }
  }
}

int ParamTable::indexOf(const std::string& name) const {
  for (std::size_t i = 0; i < defs_.size(); ++i)
    if (defs_[i].name == name) return static_cast<int>(i);
  return -1;
}

const ParamDef* ParamTable::find(const std::string& name) const {
  const int i = indexOf(name);
  return i < 0 ? nullptr : &defs_[static_cast<std::size_t>(i)];
}

// ---------------------------------------------------------------- ParamSet

ParamSet::ParamSet() : ParamSet(ParamTable::global()) {}

ParamSet::ParamSet(const ParamTable& table) : table_(&table) {
  values_.reserve(table.defs().size());
  for (const auto& d : table.defs()) values_.push_back(d.defaultValue);
}

std::size_t ParamSet::indexOrThrow(const std::string& name) const {
  const int i = table_->indexOf(name);
  if (i < 0) throw Error("unknown parameter '" + name + "'");
  return static_cast<std::size_t>(i);
}

double ParamSet::raw(const std::string& name) const { return values_[indexOrThrow(name)]; }

double ParamSet::real(const std::string& name) const {
  const auto i = indexOrThrow(name);
  if (table_->defs()[i].kind != ParamKind::Real)
    throw Error("parameter '" + name + "' is not a real number");
  return values_[i];
}

int ParamSet::integer(const std::string& name) const {
  const auto i = indexOrThrow(name);
  if (table_->defs()[i].kind != ParamKind::Integer)
    throw Error("parameter '" + name + "' is not an integer");
  return static_cast<int>(values_[i]);
}

bool ParamSet::flag(const std::string& name) const {
  const auto i = indexOrThrow(name);
  if (table_->defs()[i].kind != ParamKind::Boolean)
    throw Error("parameter '" + name + "' is not a boolean");
  return values_[i] != 0.0;
}

std::string ParamSet::choice(const std::string& name) const {
  const auto i = indexOrThrow(name);
  const auto& d = table_->defs()[i];
  if (d.kind != ParamKind::Choice) throw Error("parameter '" + name + "' is not a choice");
  return d.format(values_[i]);
}

bool ParamSet::set(const std::string& name, double value, std::string* why) {
  const int i = table_->indexOf(name);
  if (i < 0) {
    if (why) *why = "unknown parameter '" + name + "'";
    return false;
  }
  if (!table_->defs()[static_cast<std::size_t>(i)].validate(value, why)) return false;
  values_[static_cast<std::size_t>(i)] = value;
  return true;
}

bool ParamSet::setText(const std::string& name, const std::string& text, std::string* why) {
  const int i = table_->indexOf(name);
  if (i < 0) {
    if (why) *why = "unknown parameter '" + name + "'";
    return false;
  }
  double v;
  if (!table_->defs()[static_cast<std::size_t>(i)].parse(text, &v, why)) return false;
  values_[static_cast<std::size_t>(i)] = v;
  return true;
}

bool ParamSet::applyOverride(const std::string& assignment, std::string* why) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    if (why) *why = "'" + assignment + "' is not of the form name=value";
    return false;
  }
  return setText(trim(assignment.substr(0, eq)), assignment.substr(eq + 1), why);
}

void ParamSet::setOrThrow(const std::string& name, double value) {
  std::string why;
  if (!set(name, value, &why)) throw Error(why);
}

void ParamSet::setOrThrow(const std::string& name, const std::string& text) {
  std::string why;
  if (!setText(name, text, &why)) throw Error(why);
}

bool ParamSet::validate(std::string* why) const {
  for (std::size_t i = 0; i < values_.size(); ++i)
    if (!table_->defs()[i].validate(values_[i], why)) return false;
  for (const auto& m : table_->modules())
    if (m.check && !m.check(*this, why)) return false;
  return true;
}

std::string ParamSet::toJson() const {
  // Ordered by the table, grouped by module, so diffs of saved files stay readable.
  nlohmann::ordered_json params = nlohmann::ordered_json::object();
  const auto& defs = table_->defs();
  for (std::size_t i = 0; i < defs.size(); ++i) {
    const auto& d = defs[i];
    switch (d.kind) {
      case ParamKind::Real: params[d.name] = values_[i]; break;
      case ParamKind::Integer: params[d.name] = static_cast<long long>(values_[i]); break;
      case ParamKind::Boolean: params[d.name] = values_[i] != 0.0; break;
      case ParamKind::Choice: params[d.name] = d.format(values_[i]); break;
    }
  }
  nlohmann::ordered_json doc;
  doc["format"] = "monoscope-params";
  doc["version"] = 1;
  doc["params"] = params;
  return doc.dump(2) + "\n";
}

namespace {

// 1-based line of byte offset pos in text.
long lineOf(const std::string& text, std::size_t pos) {
  long line = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i)
    if (text[i] == '\n') ++line;
  return line;
}

// nlohmann's exceptions other than parse_error carry no position. For a number the parser
// rejects (out_of_range.406, e.g. 1e400) the message quotes the token: find it in the text for
// the line, and the key before it for the parameter's name.
std::string describeJsonFailure(const std::string& text, const std::string& source,
                                const nlohmann::json::exception& e) {
  const std::string msg = e.what();
  const auto q0 = msg.find('\'');
  const auto q1 = q0 == std::string::npos ? q0 : msg.find('\'', q0 + 1);
  if (e.id == 406 && q1 != std::string::npos) {
    const std::string token = msg.substr(q0 + 1, q1 - q0 - 1);
    const auto at = text.find(token);
    std::string name;
    if (at != std::string::npos) {
      // The key: the last "..." before the token, followed by a colon.
      const auto colon = text.rfind(':', at);
      const auto kq1 = colon == std::string::npos ? colon : text.rfind('"', colon);
      const auto kq0 = kq1 == std::string::npos || kq1 == 0 ? std::string::npos
                                                             : text.rfind('"', kq1 - 1);
      if (kq0 != std::string::npos) name = text.substr(kq0 + 1, kq1 - kq0 - 1);
    }
    const std::string where =
        at == std::string::npos ? source : fileLineMessage(source, lineOf(text, at), "");
    return (at == std::string::npos ? where + ": " : where) +
           (name.empty() ? std::string() : "parameter '" + name + "': ") + "number '" + token +
           "' is outside the range of a double (about 1.8e308); must be a finite number";
  }
  const auto b = msg.find("] ");
  return source + ": " + (b == std::string::npos ? msg : msg.substr(b + 2));
}

}  // namespace

void ParamSet::fromJson(const std::string& text, const std::string& source) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann's message carries "line L, column C".
    std::string msg = e.what();
    const auto p = msg.find("parse error");
    throw Error(source + ": " + (p == std::string::npos ? msg : msg.substr(p)));
  } catch (const nlohmann::json::exception& e) {
    throw Error(describeJsonFailure(text, source, e));
  }
  // Every check below tests a value's type before reading it: nlohmann's accessors throw
  // type_error on a mismatch (e.g. "format": 5), which must never escape as such.
  const auto fmt = doc.is_object() ? doc.find("format") : doc.end();
  if (!doc.is_object() || fmt == doc.end() || !fmt->is_string() ||
      fmt->get<std::string>() != "monoscope-params")
    throw Error(source + ": not a Monoscope parameter file (expected \"format\": \"monoscope-params\")");
  const auto ver = doc.find("version");
  if (ver == doc.end() || !ver->is_number_integer() || *ver != 1)
    throw Error(source + ": unsupported parameter file version (expected \"version\": 1)");
  const auto params = doc.find("params");
  if (params == doc.end() || !params->is_object())
    throw Error(source + ": missing object \"params\"");

  ParamSet next = *this;  // all-or-nothing
  try {
    for (const auto& [name, value] : params->items()) {
      const ParamDef* d = table_->find(name);
      if (!d) throw Error(source + ": unknown parameter '" + name + "'");
      std::string why;
      bool ok = false;
      if (value.is_string()) {
        ok = next.setText(name, value.get<std::string>(), &why);
      } else if (value.is_boolean()) {
        ok = d->kind == ParamKind::Boolean && next.set(name, value.get<bool>() ? 1.0 : 0.0, &why);
        if (d->kind != ParamKind::Boolean) why = "parameter '" + name + "': must be " + d->ruleText();
      } else if (value.is_number()) {
        if (d->kind == ParamKind::Boolean || d->kind == ParamKind::Choice)
          why = "parameter '" + name + "': must be " + d->ruleText();
        else
          ok = next.set(name, value.get<double>(), &why);
      } else {
        why = "parameter '" + name + "': must be " + d->ruleText();
      }
      if (!ok) throw Error(source + ": " + why);
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(describeJsonFailure(text, source, e));
  }
  std::string why;
  if (!next.validate(&why)) throw Error(source + ": " + why);
  *this = next;
}

void ParamSet::load(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error(path + ": is a folder, not a parameter file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open parameter file");
  // Bounded: a parameter file is a few kB; /dev/zero or a huge file must not fill the memory.
  constexpr std::size_t kMaxBytes = std::size_t{16} << 20;
  std::string text(kMaxBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw Error(path + ": cannot read parameter file");
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxBytes) throw Error(path + ": larger than 16 MiB: not a parameter file");
  fromJson(text, path);
}

void ParamSet::save(const std::string& path) const { writeFileAtomic(path, toJson()); }

std::vector<std::string> ParamSet::differences(const ParamSet& other) const {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < values_.size() && i < other.values_.size(); ++i)
    if (values_[i] != other.values_[i]) out.push_back(table_->defs()[i].name);
  return out;
}

}  // namespace monoscope
