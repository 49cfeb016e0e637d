// Shared by the libFuzzer targets (tests/fuzz/README.md): the input is written to files in a
// private temporary folder and a reader is run on them. A reader may only return or throw
// monoscope::Error; anything else (another exception, a crash, a sanitizer report, a hang or
// an allocation above libFuzzer's -rss_limit_mb) is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace monoscope::fuzz {

// A folder for this process's files, made once.
inline const std::string& scratchDir() {
  static const std::string dir = [] {
    const char* base = std::getenv("TMPDIR");
    std::string t = std::string(base && *base ? base : "/tmp") + "/monoscope-fuzz-XXXXXX";
    if (!::mkdtemp(t.data())) std::abort();
    return t;
  }();
  return dir;
}

// Writes bytes to scratchDir()/name (a relative path; its folders are made).
inline std::string writeScratch(const std::string& name, const std::string& bytes) {
  const std::string p = scratchDir() + "/" + name;
  std::filesystem::create_directories(std::filesystem::path(p).parent_path());
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return p;
}

// Removes scratchDir()/name if present (a part a reader may find absent).
inline void removeScratch(const std::string& name) {
  std::error_code ec;
  std::filesystem::remove(scratchDir() + "/" + name, ec);
}

// Splits the input at lines "---8<---" into up to n parts (a multi-file format's files, in a
// fixed order); missing parts are empty.
inline std::vector<std::string> splitParts(const uint8_t* data, size_t size, std::size_t n) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  const std::string sep = "\n---8<---\n";
  std::vector<std::string> parts;
  std::size_t from = 0;
  while (parts.size() + 1 < n) {
    const auto at = in.find(sep, from);
    if (at == std::string::npos) break;
    parts.push_back(in.substr(from, at - from + 1));
    from = at + sep.size();
  }
  parts.push_back(in.substr(from));
  parts.resize(n);
  return parts;
}

}  // namespace monoscope::fuzz
