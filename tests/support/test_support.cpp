#include "test_support.h"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace monoscope::test {

std::string sharedDataDir() {
  if (const char* env = std::getenv("MONOSCOPE_SHARED_DATA_DIR")) return env;
  return MONOSCOPE_SHARED_DATA_DIR;
}

bool haveSharedData(const std::string& relative) {
  return std::filesystem::exists(sharedDataDir() + "/" + relative);
}

std::string sourceDir() { return MONOSCOPE_SOURCE_DIR; }
std::string cliPath() { return MONOSCOPE_CLI_PATH; }

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

namespace {
// The list owns the clean-up, so it cannot be destroyed before the directories are removed.
struct TempDirs {
  std::vector<std::string> dirs;
  ~TempDirs() {
    for (const auto& d : dirs) {
      std::error_code ec;
      std::filesystem::remove_all(d, ec);
    }
  }
};
std::vector<std::string>& tempDirs() {
  static TempDirs t;
  return t.dirs;
}
}  // namespace

std::string tempDir(const std::string& tag) {
  std::string templ = (std::filesystem::temp_directory_path() / ("monoscope-" + tag + "-XXXXXX")).string();
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) return {};
  tempDirs().emplace_back(buf.data());
  return tempDirs().back();
}

CommandResult runCommand(const std::string& commandLine) {
  const std::string dir = tempDir("cmd");
  const std::string outPath = dir + "/out", errPath = dir + "/err";
  const std::string full = "(" + commandLine + ") >" + outPath + " 2>" + errPath;
  CommandResult r;
  const int status = std::system(full.c_str());
  r.exitCode = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
  r.out = readFile(outPath);
  r.err = readFile(errPath);
  return r;
}

void setSyntheticLogMotionNoise(ParamSet* p) {
  p->setOrThrow("alpha_for", 0.1);
  p->setOrThrow("alpha_side", 0.1);
  p->setOrThrow("alpha_rot", 0.1);
  p->setOrThrow("alpha_rot_for", 0.04);
}

}  // namespace monoscope::test
