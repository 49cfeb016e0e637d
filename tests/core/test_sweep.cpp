// Sweeps (core sweep.h, monoscope-cli sweep / sweep-run / sweep-report): spec errors name the
// field, the cross product, the merge's statistics, GNU parallel twice gives identical tables,
// a sweep killed half way resumes to the same tables, the Slurm scripts, a failed run's row.
#include <signal.h>
#include <sys/stat.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "monoscope/sweep.h"
#include "test_support.h"

extern char** environ;

namespace monoscope {
namespace {

namespace fs = std::filesystem;
using test::expectError;

const char* kHead = R"({"format": "monoscope-sweep", "version": 1, )";

SweepSpec parse(const std::string& body) { return parseSweepSpec(kHead + body, "t.sweep.json", "/base"); }

TEST(SweepSpec, ErrorsNameTheField) {
  expectError([] { parseSweepSpec(R"({"version": 1})", "s.json", "."); }, "s.json: format");
  expectError([] { parseSweepSpec(R"({"format": "monoscope-sweep", "version": 2})", "s.json", "."); },
              "s.json: version");
  expectError([] { parseSweepSpec("{", "s.json", "."); }, "s.json: parse error");
  expectError([] { parse(R"("datasets": ["a"], "seeds": [1]})"); }, "t.sweep.json: subcommand");
  expectError([] { parse(R"("subcommand": "slam", "seeds": [1]})"); }, "datasets");
  expectError([] { parse(R"("subcommand": "slam", "datasets": ["a"]})"); }, "seeds");
  expectError([] { parse(R"("subcommand": "slam", "datasets": ["a"], "seeds": [1, 1]})"); },
              "seeds[1]: repeated seed");
  expectError([] { parse(R"("subcommand": "slam", "datasets": ["a"], "seeds": [1], "bogus": 1})"); },
              "bogus: unknown field");
  expectError([] {
    parse(R"("subcommand": "slam", "datasets": ["a"], "seeds": [1], "grid": {"slam_particles": [10, -3]}})");
  }, "grid.slam_particles[1]");
  expectError([] {
    parse(R"("subcommand": "slam", "datasets": ["a"], "seeds": [1], "set": {"no_such_param": 1}})");
  }, "set.no_such_param: unknown parameter");
  expectError([] { parse(R"("subcommand": "slam", "datasets": ["a"], "seeds": [1], "set": {"seed": 1}})"); },
              "set.seed");
  expectError([] {
    parse(R"("subcommand": "slam", "datasets": [{"name": "x", "path": "a"}, {"name": "x", "path": "b"}], "seeds": [1]})");
  }, "datasets[1].name: 'x' is used twice");
  expectError([] {
    parse(R"("subcommand": "slam", "datasets": ["a"], "seeds": [1], "goals": [{"figure": "ate_m"}]})");
  }, "goals[0]: give \"min\" and/or \"max\"");
  expectError([] { parse(R"("subcommand": "slam", "datasets": ["a"], "seeds": [1], "args": ["--out", "x"]})"); },
              "args[0]");
  expectError([] { parse(R"("subcommand": "sweep", "datasets": ["a"], "seeds": [1]})"); }, "subcommand");
  expectError([] {
    parse(R"("subcommand": "slam", "datasets": [{"name": "s", "simulate": {"set": {"sim_frames": 1}}}], "seeds": [1]})");
  }, "datasets[0].simulate.set.sim_frames");
  expectError([] { parse(R"("subcommand": "slam", "datasets": ["a"], "seeds": [1], "params": ["/nonexistent.json"]})"); },
              "params[0]");
  expectError([] {
    parse(R"("subcommand": "localize", "datasets": ["a"], "seeds": [1], "grid": {"mcl_particles": [1000, 100]}})");
  }, "grid: configuration c01 (a, mcl_particles=100): parameter 'mcl_kld_min_particles'");
}

TEST(SweepSpec, RunsAreTheCrossProductSeedFastest) {
  const SweepSpec s = parse(R"("subcommand": "localize", "args": ["--global"],
      "datasets": ["logs/a#robot1", {"name": "b", "path": "/abs/b"}],
      "seeds": {"from": 1, "count": 3}, "grid": {"mcl_particles": [600, 1000]},
      "set": {"mcl_kld": true}, "goals": [{"figure": "rmse_m", "max": 0.16}]})");
  const auto runs = expandSweep(s);
  ASSERT_EQ(runs.size(), 2u * 2u * 3u);
  EXPECT_EQ(s.datasets[0].path, "/base/logs/a#robot1");
  EXPECT_EQ(s.datasets[0].name, "a#robot1");
  EXPECT_EQ(runs[0].id, "r0000");
  EXPECT_EQ(runs[4].config_id, "c01");
  EXPECT_EQ(runs[4].seed, 2);
  EXPECT_EQ(runs[4].grid.at(0).second, "1000");
  EXPECT_EQ(runs[7].dataset, 1u);
  const auto argv = sweepRunArgv(s, runs[4], "", "/o");
  const std::vector<std::string> expect = {"localize", "--dataset", "/base/logs/a#robot1", "--global",
                                           "--set", "mcl_kld=true", "--set", "mcl_particles=1000",
                                           "--set", "seed=2", "--out", "/o"};
  EXPECT_EQ(argv, expect);
  EXPECT_EQ(s.goals[0].label(), "rmse_m<=0.16");
  EXPECT_TRUE(s.goals[0].met(0.16));
  EXPECT_FALSE(s.goals[0].met(0.161));
}

TEST(SweepMerge, PercentilesInterpolateLinearly) {
  // numpy.percentile([1, 2, 3, 4], [10, 50, 90]) = 1.3, 2.5, 3.7
  EXPECT_NEAR(sweepPercentile({4, 1, 3, 2}, 0.1), 1.3, 1e-12);
  EXPECT_NEAR(sweepPercentile({4, 1, 3, 2}, 0.5), 2.5, 1e-12);
  EXPECT_NEAR(sweepPercentile({4, 1, 3, 2}, 0.9), 3.7, 1e-12);
  EXPECT_TRUE(std::isnan(sweepPercentile({}, 0.5)));
}

TEST(SweepResult, RoundTripsAndIsAbsentOrComplete) {
  const std::string d = test::tempDir("sweep_result");
  SweepResult r;
  r.index = 3;
  r.id = "r0003";
  r.config_id = "c01";
  r.dataset = "loop";
  r.seed = 7;
  r.grid = {{"slam_particles", "100"}};
  r.figures = {{"ate_best_m", 0.125}, {"lock_s", std::nan("")}};
  r.params_json = R"({"format": "monoscope-params"})";
  r.version = "0.1.0";
  writeSweepResult(d + "/result.json", r);
  EXPECT_FALSE(fs::exists(d + "/result.json.tmp"));
  const SweepResult b = readSweepResult(d + "/result.json");
  EXPECT_EQ(b.id, "r0003");
  EXPECT_EQ(b.figures.at("ate_best_m"), 0.125);
  EXPECT_TRUE(std::isnan(b.figures.at("lock_s")));
  EXPECT_TRUE(sweepResultDone(d + "/result.json"));
  std::ofstream(d + "/half.json") << R"({"format": "monoscope-sweep-result", "version": 1, "index": )";
  EXPECT_FALSE(sweepResultDone(d + "/half.json"));
}

TEST(SweepMerge, SeveralDatasetsGiveTheMeanAndTheWorstPerSeed) {
  const std::string d = test::tempDir("sweep_pool");
  const SweepSpec s = parseSweepSpec(std::string(kHead) + R"("subcommand": "localize",
      "datasets": [{"name": "a", "path": "/a"}, {"name": "b", "path": "/b"}], "seeds": [1, 2, 3],
      "goals": [{"figure": "rmse_m", "max": 0.25}]})", "p.sweep.json", d);
  const auto runs = expandSweep(s);
  // rmse_m: dataset a 0.1, 0.2, 0.3 at seeds 1-3; b 0.3, 0.1, 0.2
  const double v[6] = {0.1, 0.2, 0.3, 0.3, 0.1, 0.2};
  for (const auto& r : runs) {
    SweepResult res;
    res.index = r.index;
    res.id = r.id;
    res.config_id = r.config_id;
    res.dataset = s.datasets[r.dataset].name;
    res.seed = r.seed;
    res.figures["rmse_m"] = v[r.index];
    fs::create_directories(d + "/runs/" + r.id);
    writeSweepResult(d + "/runs/" + r.id + "/result.json", res);
  }
  const SweepTables t = mergeSweep(s, runs, d);
  ASSERT_EQ(t.summary.rows.size(), 4u);
  const auto& h = t.summary.header;
  const auto col = [&](const char* n) { return std::find(h.begin(), h.end(), n) - h.begin(); };
  const auto& mean = t.summary.rows[2];
  const auto& worst = t.summary.rows[3];
  EXPECT_EQ(mean[0], "mean00");
  EXPECT_EQ(worst[0], "max00");
  EXPECT_EQ(mean[col("rmse_m_min")], "0.15");  // seed 2: (0.2 + 0.1) / 2
  EXPECT_EQ(mean[col("rmse_m_max")], "0.25");  // seeds 3: (0.3 + 0.2) / 2
  EXPECT_EQ(worst[col("rmse_m_median")], "0.3");  // worst 0.3, 0.2, 0.3
  EXPECT_EQ(worst[col("goal rmse_m<=0.25")], "1");  // only seed 2's worst is <= 0.25
  EXPECT_EQ(mean[col("goal rmse_m<=0.25")], "3");
  EXPECT_NE(formatSweepSummary(s, t).find("| max00 "), std::string::npos);
}

// ---- through monoscope-cli: a tiny simulated bearing log, localize at 3 seeds x 2 settings ----

class SweepCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = test::tempDir("sweep_cli");
    log_ = root_ + "/log";
    const auto r = test::runCommand(test::cliPath() + " simulate --out " + log_ +
                                    " --set sim_frames=40 --set sim_width=64 --set sim_height=48"
                                    " --set sim_threads=1 --set seed=5");
    ASSERT_EQ(r.exitCode, 0) << r.err;
  }
  // A 2 x 3 sweep: mcl_particles 600 | 1000, seeds 1, 2, 3.
  static std::string writeSpec(const std::string& name, const std::string& extraDataset = "") {
    const std::string p = root_ + "/" + name;
    std::ofstream(p) << kHead << R"("subcommand": "localize", "datasets": [{"name": "tiny", "path": ")"
                     << log_ << "\"}" << extraDataset
                     << R"(], "seeds": [1, 2, 3], "grid": {"mcl_particles": [600, 1000]},
        "goals": [{"figure": "rmse_m", "max": 0.5}], "figures": ["rmse_m"]})";
    return p;
  }
  static test::CommandResult sweep(const std::string& spec, const std::string& out,
                                   const std::string& engine, const std::string& extra = "") {
    return test::runCommand(test::cliPath() + " sweep " + spec + " --engine " + engine + " --out " +
                            out + " " + extra);
  }
  static std::string root_, log_;
};
std::string SweepCli::root_, SweepCli::log_;

TEST_F(SweepCli, ParallelTwiceGivesIdenticalTables) {
  if (test::runCommand("parallel --version").exitCode != 0) GTEST_SKIP() << "GNU parallel not installed";
  const std::string spec = writeSpec("a.sweep.json");
  const auto a = sweep(spec, root_ + "/pa", "parallel", "--jobs 2");
  ASSERT_EQ(a.exitCode, 0) << a.out << a.err;
  const auto b = sweep(spec, root_ + "/pb", "parallel", "--jobs 2");
  ASSERT_EQ(b.exitCode, 0) << b.out << b.err;
  const std::string runs = test::readFile(root_ + "/pa/runs.csv");
  EXPECT_EQ(runs, test::readFile(root_ + "/pb/runs.csv"));
  EXPECT_EQ(test::readFile(root_ + "/pa/summary.csv"), test::readFile(root_ + "/pb/summary.csv"));
  EXPECT_TRUE(fs::exists(root_ + "/pa/joblog.txt"));
  const SweepTable t = readCsv(root_ + "/pa/runs.csv");
  ASSERT_EQ(t.rows.size(), 6u);
  const SweepTable s = readCsv(root_ + "/pa/summary.csv");
  ASSERT_EQ(s.rows.size(), 2u);
  EXPECT_EQ(s.header.back(), "goal rmse_m<=0.5");
  EXPECT_EQ(s.rows[1][0], "c01");
  EXPECT_NE(a.out.find("rmse_m median [p10, p90]"), std::string::npos) << a.out;
  EXPECT_NE(a.out.find("6 runs: 6 ok"), std::string::npos) << a.out;
  // Each run is the same as the subcommand run by hand.
  const auto one = test::runCommand(test::cliPath() + " localize --dataset " + log_ +
                                    " --set mcl_particles=600 --set seed=1 --out " + root_ + "/by_hand");
  ASSERT_EQ(one.exitCode, 0);
  EXPECT_EQ(test::readFile(root_ + "/by_hand/trajectory.tum"),
            test::readFile(root_ + "/pa/runs/r0000/out/trajectory.tum"));
  const std::string res = test::readFile(root_ + "/pa/runs/r0000/result.json");
  for (const char* key : {"\"params\"", "\"monoscope_version\"", "\"timings\"", "\"exit_status\": 0",
                          "\"rmse_m\"", "\"mcl_particles\": 600"})
    EXPECT_NE(res.find(key), std::string::npos) << key;
  // sweep-report re-merges to the same tables and draws a box plot per figure (matplotlib).
  if (test::runCommand("/usr/bin/python3 -c 'import matplotlib'").exitCode == 0) {
    const auto rep = test::runCommand(test::cliPath() + " sweep-report " + root_ + "/pa");
    EXPECT_EQ(rep.exitCode, 0) << rep.err;
    EXPECT_EQ(test::readFile(root_ + "/pa/runs.csv"), runs);
    EXPECT_GT(fs::file_size(root_ + "/pa/report/rmse_m.png"), 1000u);
  }
  // The same runs with another goal resume (nothing to run), the new goal in the summary.
  {
    std::string text = test::readFile(spec);
    text.replace(text.find("\"max\": 0.5"), 10, "\"max\": 0.4");
    const std::string spec2 = root_ + "/a2.sweep.json";
    std::ofstream(spec2) << text;
    const auto again = sweep(spec2, root_ + "/pa", "local");
    EXPECT_EQ(again.exitCode, 0) << again.err;
    EXPECT_NE(again.err.find("6 done, 0 to run"), std::string::npos) << again.err;
    EXPECT_NE(test::readFile(root_ + "/pa/summary.csv").find("goal rmse_m<=0.4"), std::string::npos);
  }
  // A folder holding another sweep is refused.
  const auto other = sweep(writeSpec("b.sweep.json", R"(, {"name": "x", "path": "/x"})"),
                           root_ + "/pa", "local");
  EXPECT_EQ(other.exitCode, 1);
  EXPECT_NE(other.err.find("holds another sweep"), std::string::npos) << other.err;
}

TEST_F(SweepCli, ResumesAfterBeingKilledHalfWay) {
  // Runs r0000-r0002 read the tiny log; r0003-r0005 a copy whose odometry.txt is a FIFO, so
  // r0003 blocks in its first read: the sweep is killed there, after exactly three results,
  // whatever the machine's speed. Then the FIFO becomes the file and the sweep resumes.
  const std::string blocked = root_ + "/blocked_log", copy = root_ + "/copy_log";
  fs::create_directories(blocked);
  fs::copy(log_, copy, fs::copy_options::recursive);
  for (const auto& e : fs::directory_iterator(log_))
    if (e.path().filename() != "odometry.txt") fs::create_symlink(e.path(), blocked / e.path().filename());
  ASSERT_EQ(mkfifo((blocked + "/odometry.txt").c_str(), 0644), 0);
  auto spec = [&](const std::string& name, const std::string& second) {
    const std::string p = root_ + "/" + name;
    std::ofstream(p) << kHead << R"("subcommand": "localize", "datasets": [{"name": "tiny", "path": ")"
                     << log_ << R"("}, {"name": "tiny2", "path": ")" << second
                     << R"("}], "seeds": [1, 2, 3], "grid": {"mcl_particles": [600]}})";
    return p;
  };
  const std::string specK = spec("k.sweep.json", blocked), specW = spec("w.sweep.json", copy);
  const std::string out = root_ + "/killed";
  posix_spawnattr_t at;
  posix_spawnattr_init(&at);
  posix_spawnattr_setpgroup(&at, 0);
  posix_spawnattr_setflags(&at, POSIX_SPAWN_SETPGROUP);
  const std::string cli = test::cliPath();
  std::vector<std::string> args = {cli, "sweep", specK, "--engine", "local", "--out", out};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, cli.c_str(), nullptr, &at, argv.data(), environ), 0);
  posix_spawnattr_destroy(&at);
  auto done = [&] {
    int n = 0;
    for (int i = 0; i < 6; ++i) n += sweepResultDone(out + "/runs/r000" + std::to_string(i) + "/result.json");
    return n;
  };
  // Polls until the three runs are in (no time limit of ours: ctest's timeout bounds it).
  int st = 0;
  while (done() < 3) {
    if (waitpid(pid, &st, WNOHANG) == pid) FAIL() << "the sweep ended before run r0003";
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(-pid, SIGKILL);
  waitpid(pid, &st, 0);
  ASSERT_EQ(done(), 3);
  EXPECT_FALSE(fs::exists(out + "/runs/r0003/result.json"));
  EXPECT_FALSE(fs::exists(out + "/runs.csv"));
  const auto firstTime = fs::last_write_time(out + "/runs/r0000/result.json");
  fs::remove(blocked + "/odometry.txt");
  fs::copy_file(log_ + "/odometry.txt", blocked + "/odometry.txt");
  const auto r = sweep(specK, out, "local");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("3 done, 3 to run"), std::string::npos) << r.err;
  EXPECT_EQ(fs::last_write_time(out + "/runs/r0000/result.json"), firstTime);  // not run again
  // The same tables as a sweep that ran through (the copy has the same files; the tables
  // name the dataset, not its path).
  const auto whole = sweep(specW, root_ + "/whole", "local");
  ASSERT_EQ(whole.exitCode, 0) << whole.err;
  EXPECT_EQ(test::readFile(out + "/runs.csv"), test::readFile(root_ + "/whole/runs.csv"));
  EXPECT_EQ(test::readFile(out + "/summary.csv"), test::readFile(root_ + "/whole/summary.csv"));
}

TEST_F(SweepCli, SlurmScriptHasOneArrayTaskPerRun) {
  const std::string spec = writeSpec("a.sweep.json");
  const auto r = sweep(spec, root_ + "/slurm", "slurm", "--jobs 2 --dry-run");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const std::string a = test::readFile(root_ + "/slurm/slurm/array.sh");
  EXPECT_NE(a.find("\n#SBATCH --array=0-5%2\n"), std::string::npos) << a;
  for (int i = 0; i < 6; ++i)
    EXPECT_NE(a.find("  " + std::to_string(i) + ") exec " + test::cliPath() + " sweep-run " + root_ +
                     "/slurm " + std::to_string(i) + " ;;\n"),
              std::string::npos)
        << i << "\n" << a;
  EXPECT_EQ(a.find("  6) exec"), std::string::npos);
  const std::string m = test::readFile(root_ + "/slurm/slurm/merge.sh");
  EXPECT_NE(m.find("sweep-report " + root_ + "/slurm --no-plots"), std::string::npos) << m;
  EXPECT_FALSE(fs::exists(root_ + "/slurm/runs"));  // a dry run runs nothing
}

TEST_F(SweepCli, AFailedRunIsARowWithItsError) {
  const std::string spec = writeSpec("f.sweep.json", R"(, {"name": "gone", "path": "/nonexistent/log"})");
  const auto r = sweep(spec, root_ + "/failed", "local");
  EXPECT_EQ(r.exitCode, 1);
  const SweepTable t = readCsv(root_ + "/failed/runs.csv");
  ASSERT_EQ(t.rows.size(), 12u);
  const auto col = [&](const char* n) { return std::find(t.header.begin(), t.header.end(), n) - t.header.begin(); };
  EXPECT_EQ(t.rows[0][col("status")], "ok");
  EXPECT_EQ(t.rows[6][col("status")], "failed");
  EXPECT_EQ(t.rows[6][col("dataset")], "gone");
  EXPECT_NE(t.rows[6][col("error")].find("/nonexistent/log"), std::string::npos) << t.rows[6][col("error")];
  const SweepTable s = readCsv(root_ + "/failed/summary.csv");
  ASSERT_EQ(s.rows.size(), 4u + 4u);  // 4 configurations, then mean and max over the 2 datasets
  const auto scol = [&](const char* n) { return std::find(s.header.begin(), s.header.end(), n) - s.header.begin(); };
  EXPECT_EQ(s.rows[2][scol("failed")], "3");
  EXPECT_EQ(s.rows[4][0], "mean00");
  EXPECT_EQ(s.rows[4][scol("dataset")], "mean over 2 datasets");
  EXPECT_EQ(s.rows[4][scol("ok")], "0");  // no seed has both datasets' runs
  EXPECT_EQ(s.rows[4][scol("rmse_m_median")], "nan");
  // sweep-report re-merges to the same tables.
  const std::string before = test::readFile(root_ + "/failed/runs.csv");
  const auto rep = test::runCommand(test::cliPath() + " sweep-report " + root_ + "/failed --no-plots");
  EXPECT_EQ(rep.exitCode, 1);
  EXPECT_EQ(test::readFile(root_ + "/failed/runs.csv"), before);
}

}  // namespace
}  // namespace monoscope
