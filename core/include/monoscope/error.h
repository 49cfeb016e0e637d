// Monoscope: the one error type thrown at I/O and validation edges.
//
//   if (!in) throw Error(fileLineMessage(path, line, "expected 4 numbers"));
//   try { ... } catch (const monoscope::Error& e) { report(e.what()); }
//
// Library code never prints. It returns values, or throws monoscope::Error whose message
// names what was wrong: the file and line, or the parameter and the rule it broke.
#pragma once

#include <stdexcept>
#include <string>

namespace monoscope {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// "path:line: message", the form every reader uses for malformed input.
inline std::string fileLineMessage(const std::string& path, long line, const std::string& msg) {
  return path + ":" + std::to_string(line) + ": " + msg;
}

}  // namespace monoscope
