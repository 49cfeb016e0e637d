// Monoscope: the parameter table. One definition per parameter.
//
//   #define MONOSCOPE_FOO_PARAMS(REAL, INT, BOOL, CHOICE)   (lines joined with backslashes)
//     REAL(foo_gain, 0.5, 0.0, 1.0, "", "Foo: the gain")
//   struct FooOptions { MONOSCOPE_OPTIONS_FIELDS(MONOSCOPE_FOO_PARAMS) ... };
//
//   ParamSet p;                       // every parameter at its default
//   p.load("params.json");            // all-or-nothing; throws Error naming file and parameter
//   p.setText("foo_gain", "0.7", &why);
//   FooOptions o = FooOptions::fromParams(p);
//
// Each module lists its parameters once, as an X-macro in its own public header: REAL and INT
// (default, range, unit, help), BOOL, CHOICE ("a|b|c"). That list gives the Options fields with
// in-class defaults, the rows of the global table (ParamTable::global()), and the reading and
// writing of Options; the table drives validation, JSON parameter files, `--set name=value` and
// the GUI's parameter panel. docs/developing.md ("Parameters") says how to add a module;
// docs/parameters.md (generated) lists every parameter and the file format.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace monoscope {

enum class ParamKind { Real, Integer, Boolean, Choice };

struct ParamDef {
  std::string name;
  ParamKind kind = ParamKind::Real;
  std::string unit;              // "m", "rad", "m/m", "rad/m", "px", "" (dimensionless count)
  double defaultValue = 0.0;     // Choice: the index into `choices`
  double min = 0.0;              // inclusive; Real and Integer only
  double max = 0.0;              // inclusive; Real and Integer only
  std::vector<std::string> choices;  // Choice only
  std::string help;              // one sentence or two, shown in the panel and in --help
  std::string group;             // the module: "general", "motion", "preview", ...

  static ParamDef real(const char* name, double def, double lo, double hi, const char* unit,
                       const char* help);
  static ParamDef integer(const char* name, long long def, long long lo, long long hi,
                          const char* unit, const char* help);
  static ParamDef boolean(const char* name, bool def, const char* help);
  static ParamDef choice(const char* name, const char* def, const char* choices,
                         const char* help);

  // True when v is acceptable; otherwise why = "parameter 'name' = v: must be ...".
  bool validate(double v, std::string* why) const;
  // Parses user text ("0.1", "on", "rfr") into the stored double; false with why on error.
  bool parse(const std::string& text, double* v, std::string* why) const;
  // Formats a stored value for display and files ("0.05", "true", "fsr").
  std::string format(double v) const;
  // "[0, 5] m/m", "true|false", "fsr|rfr": the rule, for messages and --help.
  std::string ruleText() const;
};

class ParamSet;

// A module's block of the table, plus rules that involve several of its parameters
// (e.g. min_depth < max_depth). `check` may be empty.
struct ParamModule {
  std::string group;
  std::string title;  // shown as the panel's group title
  std::vector<ParamDef> defs;
  std::function<bool(const ParamSet&, std::string* why)> check;
};

class ParamTable {
 public:
  // Every parameter of every module (core/src/params_registry.cpp lists the modules).
  static const ParamTable& global();

  explicit ParamTable(std::vector<ParamModule> modules);  // throws Error on duplicate names
  const std::vector<ParamDef>& defs() const { return defs_; }
  const std::vector<ParamModule>& modules() const { return modules_; }
  // Index of a parameter, or -1.
  int indexOf(const std::string& name) const;
  const ParamDef* find(const std::string& name) const;

 private:
  std::vector<ParamModule> modules_;
  std::vector<ParamDef> defs_;
};

// A full set of values for the global table, starting at the defaults.
class ParamSet {
 public:
  ParamSet();  // defaults of ParamTable::global()
  explicit ParamSet(const ParamTable& table);

  const ParamTable& table() const { return *table_; }

  // Typed reads; throw Error for an unknown name or a kind mismatch (a programming error).
  double real(const std::string& name) const;
  int integer(const std::string& name) const;
  bool flag(const std::string& name) const;
  std::string choice(const std::string& name) const;
  // Raw stored value (Choice: index, Boolean: 0/1).
  double raw(const std::string& name) const;
  double rawAt(std::size_t index) const { return values_[index]; }

  // Set one value; false with why (parameter and rule) when invalid; unchanged then.
  bool set(const std::string& name, double value, std::string* why);
  bool setText(const std::string& name, const std::string& text, std::string* why);
  // "name=value", as given to --set. Unknown names and malformed text fail with why.
  bool applyOverride(const std::string& assignment, std::string* why);
  // Throwing forms, for code paths where a failure is a bug or an edge (CLI, tests).
  void setOrThrow(const std::string& name, double value);
  void setOrThrow(const std::string& name, const std::string& text);

  // Runs every module's cross-parameter rule.
  bool validate(std::string* why) const;

  // JSON parameter files; load is all-or-nothing and throws Error naming the file.
  void load(const std::string& path);
  void save(const std::string& path) const;
  std::string toJson() const;
  void fromJson(const std::string& text, const std::string& sourceName);

  // Names whose values differ from `other` (same table).
  std::vector<std::string> differences(const ParamSet& other) const;
  bool operator==(const ParamSet& o) const { return values_ == o.values_; }
  bool operator!=(const ParamSet& o) const { return !(*this == o); }

  // The `seed` parameter, for seeding generators.
  std::uint64_t seed() const { return static_cast<std::uint64_t>(integer("seed")); }

 private:
  std::size_t indexOrThrow(const std::string& name) const;
  const ParamTable* table_;
  std::vector<double> values_;
};

namespace detail {
bool checkField(const char* name, double value, std::string* why);
bool checkChoiceField(const char* name, const std::string& value, std::string* why);
std::vector<ParamDef> withGroup(std::vector<ParamDef> defs, const char* group);
}  // namespace detail

}  // namespace monoscope

// ---- X-macro helpers: expand a module's list into fields, table rows, reads, writes ----
#define MONOSCOPE_F_REAL_(n, d, lo, hi, u, h) double n = d;
#define MONOSCOPE_F_INT_(n, d, lo, hi, u, h) int n = d;
#define MONOSCOPE_F_BOOL_(n, d, h) bool n = d;
#define MONOSCOPE_F_CHOICE_(n, d, c, h) std::string n = d;
// Inside a struct: one field per parameter with its default.
#define MONOSCOPE_OPTIONS_FIELDS(LIST) \
  LIST(MONOSCOPE_F_REAL_, MONOSCOPE_F_INT_, MONOSCOPE_F_BOOL_, MONOSCOPE_F_CHOICE_)

#define MONOSCOPE_D_REAL_(n, d, lo, hi, u, h) ::monoscope::ParamDef::real(#n, d, lo, hi, u, h),
#define MONOSCOPE_D_INT_(n, d, lo, hi, u, h) ::monoscope::ParamDef::integer(#n, d, lo, hi, u, h),
#define MONOSCOPE_D_BOOL_(n, d, h) ::monoscope::ParamDef::boolean(#n, d, h),
#define MONOSCOPE_D_CHOICE_(n, d, c, h) ::monoscope::ParamDef::choice(#n, d, c, h),
// A std::vector<ParamDef> with every parameter of the list, tagged with `group`.
#define MONOSCOPE_PARAM_DEFS(LIST, group)                                                  \
  ::monoscope::detail::withGroup(                                                          \
      std::vector<::monoscope::ParamDef>{LIST(MONOSCOPE_D_REAL_, MONOSCOPE_D_INT_,          \
                                              MONOSCOPE_D_BOOL_, MONOSCOPE_D_CHOICE_)},     \
      group)

#define MONOSCOPE_R_REAL_(n, d, lo, hi, u, h) o_.n = p_.real(#n);
#define MONOSCOPE_R_INT_(n, d, lo, hi, u, h) o_.n = p_.integer(#n);
#define MONOSCOPE_R_BOOL_(n, d, h) o_.n = p_.flag(#n);
#define MONOSCOPE_R_CHOICE_(n, d, c, h) o_.n = p_.choice(#n);
// Statements that copy every listed parameter from ParamSet `p_` into options `o_`.
#define MONOSCOPE_READ_PARAMS(LIST) \
  LIST(MONOSCOPE_R_REAL_, MONOSCOPE_R_INT_, MONOSCOPE_R_BOOL_, MONOSCOPE_R_CHOICE_)

#define MONOSCOPE_W_REAL_(n, d, lo, hi, u, h) p_.setOrThrow(#n, static_cast<double>(o_.n));
#define MONOSCOPE_W_INT_(n, d, lo, hi, u, h) p_.setOrThrow(#n, static_cast<double>(o_.n));
#define MONOSCOPE_W_BOOL_(n, d, h) p_.setOrThrow(#n, o_.n ? 1.0 : 0.0);
#define MONOSCOPE_W_CHOICE_(n, d, c, h) p_.setOrThrow(#n, o_.n);
// Statements that copy every listed field of `o_` into ParamSet `p_` (throws if invalid).
#define MONOSCOPE_WRITE_PARAMS(LIST) \
  LIST(MONOSCOPE_W_REAL_, MONOSCOPE_W_INT_, MONOSCOPE_W_BOOL_, MONOSCOPE_W_CHOICE_)

#define MONOSCOPE_V_REAL_(n, d, lo, hi, u, h) \
  if (!::monoscope::detail::checkField(#n, o_.n, why_)) return false;
#define MONOSCOPE_V_INT_(n, d, lo, hi, u, h) \
  if (!::monoscope::detail::checkField(#n, static_cast<double>(o_.n), why_)) return false;
#define MONOSCOPE_V_BOOL_(n, d, h)
#define MONOSCOPE_V_CHOICE_(n, d, c, h) \
  if (!::monoscope::detail::checkChoiceField(#n, o_.n, why_)) return false;
// Statements that return false (with why_) when a field of `o_` breaks its rule.
#define MONOSCOPE_VALIDATE_FIELDS(LIST) \
  LIST(MONOSCOPE_V_REAL_, MONOSCOPE_V_INT_, MONOSCOPE_V_BOOL_, MONOSCOPE_V_CHOICE_)
