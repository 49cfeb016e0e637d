#include "dataset/text_table.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "monoscope/error.h"

namespace monoscope::detail {

namespace {
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  const std::size_t n = s.size();
  while (i < n) {
    while (i < n && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    if (i >= n) break;
    std::size_t j = i;
    while (j < n && s[j] != ' ' && s[j] != '\t' && s[j] != '\r') ++j;
    out.emplace_back(s, i, j - i);
    i = j;
  }
  return out;
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
}  // namespace

std::vector<TextRow> readTextTable(const std::string& path, const TextTableOptions& o,
                                   std::vector<std::string>* warnings) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (!std::filesystem::exists(path)) throw Error(path + ": cannot open (no such file)");
    throw Error(path + ": cannot open (permission denied or not a file)");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(path + ": read error");
  const std::string text = ss.str();
  const bool endsWithNewline = !text.empty() && text.back() == '\n';

  std::vector<TextRow> rows;
  std::size_t pos = 0;
  long line = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    const bool last = end == std::string::npos;
    if (last) end = text.size();
    ++line;
    std::string s = text.substr(pos, end - pos);
    pos = end + 1;
    if (s.find('\0') != std::string::npos)
      throw Error(fileLineMessage(path, line, "binary data (NUL byte) in a text log"));
    std::size_t first = s.find_first_not_of(" \t\r");
    if (first == std::string::npos || s[first] == o.comment) continue;
    TextRow r;
    r.line = line;
    r.fields = split(s);
    r.unterminated = last && !endsWithNewline;
    if (r.fields.empty()) continue;
    const bool tooFew = r.fields.size() < o.min_fields;
    const bool tooMany = o.max_fields != 0 && r.fields.size() > o.max_fields;
    if (tooFew && last && !endsWithNewline) {
      const std::string m = "truncated last line (" + std::to_string(r.fields.size()) +
                            " of " + std::to_string(o.min_fields) +
                            " fields, no final newline)";
      if (o.strict) throw Error(fileLineMessage(path, line, m + "; refused (data_strict)"));
      if (warnings) warnings->push_back(fileLineMessage(path, line, m + ": dropped"));
      break;
    }
    if (tooFew || tooMany) {
      std::string want = std::to_string(o.min_fields);
      if (o.max_fields == 0) want = "at least " + want;
      else if (o.max_fields != o.min_fields) want += " to " + std::to_string(o.max_fields);
      throw Error(fileLineMessage(path, line,
                                  "malformed line: " + std::to_string(r.fields.size()) +
                                      " fields, expected " + want));
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

double fieldNumber(const std::string& path, const TextRow& r, std::size_t i, const char* what) {
  if (i >= r.fields.size())
    throw Error(fileLineMessage(path, r.line, std::string("missing field: ") + what));
  const std::string& s = r.fields[i];
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0')
    throw Error(fileLineMessage(path, r.line,
                                std::string(what) + " '" + s + "' is not a number"));
  if (std::isnan(v))
    throw Error(fileLineMessage(path, r.line, std::string(what) + " is NaN"));
  if (!std::isfinite(v) || errno == ERANGE)
    throw Error(fileLineMessage(path, r.line,
                                std::string(what) + " '" + s + "' is infinite or out of range"));
  return v;
}

long long fieldInteger(const std::string& path, const TextRow& r, std::size_t i,
                       const char* what) {
  if (i >= r.fields.size())
    throw Error(fileLineMessage(path, r.line, std::string("missing field: ") + what));
  const std::string& s = r.fields[i];
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0' || errno == ERANGE)
    throw Error(fileLineMessage(path, r.line,
                                std::string(what) + " '" + s + "' is not an integer"));
  return v;
}

void checkTimeOrder(const std::string& path, long line, double t, double prevT, long prevLine,
                    bool strictlyIncreasing) {
  if (prevLine <= 0) return;
  if (t < prevT || (strictlyIncreasing && t == prevT))
    throw Error(fileLineMessage(
        path, line,
        "non-monotonic timestamp " + fmt(t) + (t == prevT ? " repeats" : " goes backwards") +
            " (previous " + fmt(prevT) + " at line " + std::to_string(prevLine) + ")"));
}

double TimeColumn::read(const TextRow& r) {
  const double t = fieldNumber(path_, r, 0, "time");
  checkTimeOrder(path_, r.line, t, prevT_, prevLine_, strict_);
  prevT_ = t;
  prevLine_ = r.line;
  return t;
}

bool fileExists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

std::string joinPath(const std::string& dir, const std::string& rel) {
  if (!rel.empty() && rel[0] == '/') return rel;
  return (std::filesystem::path(dir) / rel).lexically_normal().string();
}

}  // namespace monoscope::detail
