// Helpers shared by Monoscope's tests.
#pragma once

#include <string>

#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/params.h"

namespace monoscope::test {

// Expects f() to throw monoscope::Error with `part` in its message.
template <class F>
void expectError(F f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no error (expected one mentioning '" << part << "')";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

// ../shared/data (or MONOSCOPE_SHARED_DATA_DIR): read-only, never copied into the repo.
std::string sharedDataDir();
// True when sharedDataDir()/relative exists.
bool haveSharedData(const std::string& relative);
std::string sourceDir();
std::string cliPath();

struct CommandResult {
  int exitCode = -1;
  std::string out;
  std::string err;
};
// Runs a shell command line; captures stdout and stderr.
CommandResult runCommand(const std::string& commandLine);

std::string readFile(const std::string& path);
// A fresh empty temporary directory, removed at process exit.
std::string tempDir(const std::string& tag);

// Motion alphas for makeSyntheticBearingLog's odometry noise (5% of the forward step, 5% of the
// rotation, 0.02 rad per metre) with a margin: alpha_for, alpha_side, alpha_rot 0.1,
// alpha_rot_for 0.04.
void setSyntheticLogMotionNoise(ParamSet* p);

}  // namespace monoscope::test

// Skips the current test, with a clear message, when shared data is absent (a user's machine).
// In CI the data is always there, so a skip there means a broken checkout layout.
#define MONOSCOPE_REQUIRE_SHARED_DATA(relative)                                            \
  do {                                                                                      \
    if (!::monoscope::test::haveSharedData(relative))                                      \
      GTEST_SKIP() << "shared test data not found: " << ::monoscope::test::sharedDataDir() \
                   << "/" << (relative)                                                     \
                   << " (set -DMONOSCOPE_SHARED_DATA_DIR=... to run this test)";            \
  } while (0)
