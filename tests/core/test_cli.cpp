// monoscope-cli: the motion command, usage errors, --help on every command.
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include "monoscope/motion.h"
#include "test_support.h"

using monoscope::test::cliPath;
using monoscope::test::runCommand;

namespace {
std::vector<std::vector<double>> parseRows(const std::string& text) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<double> row;
    double v;
    while (ls >> v) row.push_back(v);
    rows.push_back(row);
  }
  return rows;
}
}  // namespace

TEST(CliMotion, PrintsOnePosePerLineAroundTheTarget) {
  const auto r = runCommand(cliPath() +
                            " motion --model fsr --from 0 0 0 --to 0 1 0 --samples 2000 --seed 3"
                            " --set alpha_for=0.1 --set alpha_rot_for=0");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto rows = parseRows(r.out);
  ASSERT_EQ(rows.size(), 2000u);
  double my = 0;
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 3u);
    EXPECT_EQ(row[0], 0.0);
    EXPECT_EQ(row[2], 0.0);  // alpha_rot_for = 0, no rotation: heading exact
    my += row[1];
  }
  my /= 2000;
  EXPECT_NEAR(my, 1.0, 5 * 0.1 / std::sqrt(2000.0));
}

TEST(CliMotion, SameSeedSameOutputDifferentSeedDifferent) {
  const std::string base = cliPath() + " motion --model rfr --from 1 2 0.5 --to 1.5 2.5 0.7 --samples 50";
  const auto a = runCommand(base + " --seed 11");
  const auto b = runCommand(base + " --seed 11");
  const auto c = runCommand(base + " --seed 12");
  ASSERT_EQ(a.exitCode, 0) << a.err;
  EXPECT_EQ(a.out, b.out);
  EXPECT_NE(a.out, c.out);
}

TEST(CliMotion, MatchesTheLibraryBitForBit) {
  const auto r = runCommand(cliPath() + " motion --model fsr --from 0 0 0 --to 0.2 0.9 0.3 --samples 3 --seed 5");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  monoscope::MotionOptions o;
  const auto m = monoscope::makeMotionModel(o);
  monoscope::Rng rng(5);
  std::string expected;
  for (int i = 0; i < 3; ++i) {
    const auto p = m->sample({0, 0, 0}, {0, 0, 0}, {0.2, 0.9, 0.3}, rng);
    char buf[128];
    std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", p.x, p.y, p.beta);
    expected += buf;
  }
  EXPECT_EQ(r.out, expected);
}

TEST(CliMotion, UsageErrorsExitTwoWithMessage) {
  auto r = runCommand(cliPath() + " motion --from 0 0 --to 0 1 0");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("usage:"), std::string::npos) << r.err;
  r = runCommand(cliPath() + " motion --to 0 1 0");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("--from"), std::string::npos) << r.err;
  r = runCommand(cliPath() + " motion --from 0 0 0 --to 0 1 0 --set alpha_for=-1");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("alpha_for"), std::string::npos) << r.err;
  r = runCommand(cliPath() + " motion --from 0 0 0 --to 0 1 0 --model spline");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("fsr|rfr"), std::string::npos) << r.err;
  r = runCommand(cliPath() + " motion --from 0 0 nan --to 0 1 0");
  EXPECT_EQ(r.exitCode, 2);
  r = runCommand(cliPath() + " nosuchcommand");
  EXPECT_EQ(r.exitCode, 2);
  r = runCommand(cliPath());
  EXPECT_EQ(r.exitCode, 2);
}

TEST(Cli, HelpOnEveryCommand) {
  const auto list = runCommand(cliPath() + " --help");
  ASSERT_EQ(list.exitCode, 0);
  std::istringstream in(list.out);
  std::string line;
  int commands = 0;
  bool inList = false;
  while (std::getline(in, line)) {
    if (line == "commands:") { inList = true; continue; }
    if (!inList || line.empty()) { if (inList) break; continue; }
    std::istringstream ls(line);
    std::string name;
    ls >> name;
    const auto h = runCommand(cliPath() + " " + name + " --help");
    EXPECT_EQ(h.exitCode, 0) << name;
    EXPECT_NE(h.out.find("usage: monoscope-cli " + name), std::string::npos) << name << h.out;
    ++commands;
  }
  EXPECT_GE(commands, 2);
}
