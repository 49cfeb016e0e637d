// The demo cache: the app's default log, generated once and reused (simulator.h).
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "monoscope/atomic_file.h"
#include "monoscope/error.h"
#include "monoscope/simulator.h"
#include "sim_internal.h"

namespace monoscope {

namespace fs = std::filesystem;
using sim_detail::kPhotos;

std::string demoCacheRoot() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return (fs::path(x) / "monoscope").string();
  if (const char* h = std::getenv("HOME"); h && *h)
    return (fs::path(h) / ".cache" / "monoscope").string();
  return (fs::temp_directory_path() / "monoscope-cache").string();
}

std::string ensureDemoLog(const ParamSet& p, const ProgressFn& progress,
                          const std::string& cacheRoot) {
  const SimulatorOptions o = SimulatorOptions::fromParams(p);
  // The key: the generator version, every option, and the textures that are present.
  std::string key = "v" + std::to_string(kSimulatorVersion) + "\n" + o.canonical();
  for (const char* name : kPhotos) {
    std::error_code ec;
    const auto sz = fs::file_size(fs::path(o.texture_dir) / name, ec);
    key += std::string(name) + "=" + (ec ? std::string("-") : std::to_string(sz)) + "\n";
  }
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char c : key) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  const fs::path root = cacheRoot.empty() ? fs::path(demoCacheRoot()) : fs::path(cacheRoot);
  const fs::path dir = root / ("demo-v" + std::to_string(kSimulatorVersion) + "-" + hex);
  const fs::path done = dir / ".complete";
  std::error_code ec;
  if (fs::exists(done, ec)) return dir.string();
  fs::create_directories(root, ec);
  if (!fs::is_directory(root)) throw Error(root.string() + ": cannot create the demo cache folder");
  const fs::path tmp = root / (".tmp-" + std::string(hex) + "-" + std::to_string(::getpid()));
  fs::remove_all(tmp, ec);
  try {
    simulateLog(o, tmp.string(), progress);
    // Image paths in images.txt are relative, so the folder can be renamed.
    writeFileAtomic((tmp / ".complete").string(), key);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  fs::rename(tmp, dir, ec);
  if (ec) {
    // Another process finished first: use its log.
    fs::remove_all(tmp, ec);
    if (!fs::exists(done)) throw Error(dir.string() + ": cannot store the demo log in the cache");
  }
  return dir.string();
}

}  // namespace monoscope
