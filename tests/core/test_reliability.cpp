// Reliability: atomic outputs, parameter files that never abort, output folders, stdout
// failures, readers' limits, and a run stopped by SIGINT / SIGTERM.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "monoscope/atomic_file.h"
#include "monoscope/camera.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/evaluation.h"
#include "monoscope/localization.h"
#include "monoscope/params.h"
#include "monoscope/slam_filter.h"
#include "monoscope/slam_options.h"
#include "monoscope/slam_runner.h"
#include "monoscope/sweep.h"
#include "test_support.h"

namespace fs = std::filesystem;
using namespace monoscope;

namespace {

void write(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

std::vector<std::string> namesIn(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::size_t lineCount(const std::string& s) {
  return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n'));
}

}  // namespace

// ---------------------------------------------------------------- AtomicFile

TEST(AtomicFile, WritesAndLeavesNoTemporary) {
  const std::string dir = test::tempDir("atomic");
  writeFileAtomic(dir + "/a.txt", "hello\n");
  EXPECT_EQ(test::readFile(dir + "/a.txt"), "hello\n");
  EXPECT_EQ(namesIn(dir), std::vector<std::string>{"a.txt"});
  // A new file gets 0666 minus the umask; an existing one keeps its mode.
  ::chmod((dir + "/a.txt").c_str(), 0640);
  writeFileAtomic(dir + "/a.txt", "again\n");
  struct stat st;
  ASSERT_EQ(::stat((dir + "/a.txt").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
}

TEST(AtomicFile, WithoutCommitTheOldContentsStay) {
  const std::string dir = test::tempDir("atomic-abort");
  writeFileAtomic(dir + "/a.txt", "old\n");
  {
    AtomicFile f(dir + "/a.txt");
    f.write("new but never committed");
  }
  EXPECT_EQ(test::readFile(dir + "/a.txt"), "old\n");
  EXPECT_EQ(namesIn(dir), std::vector<std::string>{"a.txt"});
}

TEST(AtomicFile, SymlinkIsWrittenThroughAndStaysALink) {
  const std::string dir = test::tempDir("atomic-link");
  write(dir + "/target.txt", "old\n");
  fs::create_symlink("target.txt", dir + "/link.txt");
  writeFileAtomic(dir + "/link.txt", "new\n");
  EXPECT_TRUE(fs::is_symlink(dir + "/link.txt"));
  EXPECT_EQ(test::readFile(dir + "/target.txt"), "new\n");
  // A dangling link: its target is created.
  fs::create_symlink("made.txt", dir + "/dangling.txt");
  writeFileAtomic(dir + "/dangling.txt", "x\n");
  EXPECT_TRUE(fs::is_symlink(dir + "/dangling.txt"));
  EXPECT_EQ(test::readFile(dir + "/made.txt"), "x\n");
}

TEST(AtomicFile, DevicesAreWrittenInPlaceFoldersRefused) {
  writeFileAtomic("/dev/null", "discarded\n");
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  if (fs::exists("/dev/full")) {
    test::expectError([] { writeFileAtomic("/dev/full", std::string(100000, 'x')); },
                      "/dev/full: write failed");
    EXPECT_TRUE(fs::is_character_file("/dev/full"));
  }
  const std::string dir = test::tempDir("atomic-dir");
  test::expectError([&] { writeFileAtomic(dir, "x"); }, "is a folder");
  test::expectError([&] { writeFileAtomic(dir + "/no/such/folder/a.txt", "x"); },
                    "cannot create a temporary file");
}

TEST(AtomicFile, CoreWritersAreAtomic) {
  const std::string dir = test::tempDir("atomic-writers");
  std::vector<TimedPose> poses = {{1.0, Pose2(0, 0, 0)}, {2.0, Pose2(1, 0, 0)}};
  writeTumTrajectory(dir + "/a.tum", poses);
  writeKittiTrajectory(dir + "/a.kitti", poses);
  ParamSet().save(dir + "/p.json");
  EXPECT_EQ(readTrajectory(dir + "/a.tum").size(), 2u);
  EXPECT_EQ(namesIn(dir), (std::vector<std::string>{"a.kitti", "a.tum", "p.json"}));
  test::expectError([&] { writeTumTrajectory(dir, poses); }, "is a folder");
  if (fs::exists("/dev/full"))
    test::expectError([] { ParamSet().save("/dev/full"); }, "/dev/full");
}

// ---------------------------------------------------------------- parameter files

TEST(ParamFiles, EveryJsonFailureIsOurError) {
  struct Case {
    const char* text;
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      // out_of_range.406: the number does not fit a double.
      {"{\"format\": \"monoscope-params\", \"version\": 1,\n \"params\": {\"alpha_for\": 1e400}}",
       {"p.json:2", "alpha_for", "1e400", "finite number"}},
      // type_error.302 in the old code: "format" of the wrong type.
      {"{\"format\": 5, \"version\": 1, \"params\": {}}", {"p.json", "monoscope-params"}},
      {"{\"format\": \"monoscope-params\", \"version\": \"1\", \"params\": {}}",
       {"p.json", "version"}},
      {"{\"format\": \"monoscope-params\", \"version\": 1, \"params\": [1, 2]}",
       {"p.json", "params"}},
      {"{\"format\": \"monoscope-params\", \"version\": 1, \"params\": {\"alpha_for\": null}}",
       {"p.json", "alpha_for", "finite number"}},
      {"{\"format\": \"monoscope-params\", \"version\": 1, \"params\": {\"alpha_for\": [1]}}",
       {"p.json", "alpha_for"}},
      {"{\"format\": \"monoscope-params\", \"version\": 1, \"params\": {\"motion_model\": 5}}",
       {"p.json", "motion_model", "fsr"}},
      {"[1, 2, 3]", {"p.json", "monoscope-params"}},
      {"\"text\"", {"p.json", "monoscope-params"}},
      {"{\"format\": \"monoscope-params\", \"version\": 1e400}", {"p.json:1", "1e400"}},
      {"{\"format\": \"monoscope-params\",", {"p.json", "parse error"}},
      {"", {"p.json", "parse error"}},
      {"{\"format\": \"monoscope-params\", \"version\": 18446744073709551616, \"params\": {}}",
       {"p.json", "version"}},
  };
  for (const auto& c : cases) {
    ParamSet p;
    const ParamSet before = p;
    try {
      p.fromJson(c.text, "p.json");
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const Error& e) {
      for (const auto& n : c.needles)
        EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << c.text << " -> " << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not a monoscope::Error: " << e.what() << " for " << c.text;
    }
    EXPECT_TRUE(p.differences(before).empty()) << c.text;  // all-or-nothing
  }
}

TEST(ParamFiles, CliReportsThemAsErrorsNamingTheFile) {
  const std::string dir = test::tempDir("params-cli");
  write(dir + "/big.json",
        "{\"format\": \"monoscope-params\", \"version\": 1, \"params\": {\"alpha_for\": 1e400}}");
  write(dir + "/fmt.json", "{\"format\": 5}");
  for (const char* f : {"big.json", "fmt.json"}) {
    const auto r = test::runCommand(test::cliPath() + " params --params " + dir + "/" + f);
    EXPECT_EQ(r.exitCode, 1) << r.err;
    EXPECT_NE(r.err.find(std::string("error: ") + dir + "/" + f), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  }
  const auto r = test::runCommand(test::cliPath() + " params --params " + dir);
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("is a folder"), std::string::npos) << r.err;
  if (fs::exists("/dev/zero")) {  // endless input: bounded, not read into memory forever
    const auto z = test::runCommand(test::cliPath() + " params --params /dev/zero");
    EXPECT_EQ(z.exitCode, 1);
    EXPECT_NE(z.err.find("16 MiB"), std::string::npos) << z.err;
  }
}

// ---------------------------------------------------------------- CLI outputs

TEST(CliOutputs, OutFolderRulesAndForce) {
  const std::string cli = test::cliPath();
  const std::string base = test::tempDir("out-rules");
  const std::string run = cli + " localize --demo --set mcl_particles=500 --out ";
  // --out naming a file: a clear error, not an internal one.
  write(base + "/afile", "x");
  auto r = test::runCommand(run + base + "/afile");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("names a file, not a folder"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  // A new folder: created; the run's record lists its files.
  const std::string out = base + "/run";
  r = test::runCommand(run + out);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(namesIn(out), (std::vector<std::string>{".monoscope-run", "frames.csv", "params.json",
                                                    "summary.txt", "trajectory.tum"}));
  EXPECT_EQ(test::readFile(out + "/summary.txt").rfind("complete: 601 frames\nframes 601", 0), 0u);
  // Again without --force: refused, nothing touched.
  const std::string before = test::readFile(out + "/frames.csv");
  r = test::runCommand(run + out);
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(test::readFile(out + "/frames.csv"), before);
  // With --force: the earlier run's files are replaced; files of an earlier slam run with
  // outputs this run does not write (island_*.tum) are gone.
  write(out + "/island_3.tum", "stale");
  std::string rec = test::readFile(out + "/.monoscope-run");
  write(out + "/.monoscope-run", rec + "file island_3.tum\n");
  r = test::runCommand(run + out + " --force");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_FALSE(fs::exists(out + "/island_3.tum"));
  // A file the run did not write: refused even with --force, and kept.
  write(out + "/notes.txt", "mine");
  r = test::runCommand(run + out + " --force");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("notes.txt"), std::string::npos) << r.err;
  EXPECT_EQ(test::readFile(out + "/notes.txt"), "mine");
  // A folder of other files: refused.
  const std::string other = test::tempDir("out-other");
  write(other + "/x.txt", "x");
  r = test::runCommand(run + other + " --force");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("not empty"), std::string::npos) << r.err;
}

TEST(CliOutputs, StdoutWriteFailuresExitNonZero) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const std::string cli = test::cliPath();
  const std::string dir = test::tempDir("devfull");
  writeTumTrajectory(dir + "/a.tum", {{1.0, Pose2(0, 0, 0)}, {2.0, Pose2(1, 0, 0)}});
  write(dir + "/run.log", "ODOM 1.0 2.0 0.0 0.1 0 0 100.0 host 100.0\n"
                          "ODOM 1.1 2.0 0.0 0.1 0 0 100.1 host 100.1\n");
  for (const std::string& cmd :
       {std::string("params"), std::string("params --json"),
        "eval --json --gt " + dir + "/a.tum --est " + dir + "/a.tum", "dataset " + dir + "/run.log"}) {
    const auto r = test::runCommand(cli + " " + cmd + " >/dev/full");
    EXPECT_NE(r.exitCode, 0) << cmd;
    EXPECT_NE(r.err.find("cannot write to standard output"), std::string::npos) << cmd << ": "
                                                                                << r.err;
  }
  // params --write /dev/full: the device is written (and fails), never replaced.
  const auto r = test::runCommand(cli + " params --write /dev/full");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("/dev/full"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_character_file("/dev/full"));
}

TEST(CliOutputs, EvalJsonHasNoInfOrNan) {
  const std::string dir = test::tempDir("evaljson");
  // Errors of 1e200 m: their squares overflow, the RMSE is inf, which JSON cannot say.
  writeTumTrajectory(dir + "/gt.tum", {{1.0, Pose2(0, 0, 0)}, {2.0, Pose2(0, 0, 0)}});
  writeTumTrajectory(dir + "/est.tum", {{1.0, Pose2(1e200, 0, 0)}, {2.0, Pose2(1e200, 0, 0)}});
  const auto r = test::runCommand(test::cliPath() + " eval --json --gt " + dir + "/gt.tum --est " +
                                  dir + "/est.tum");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(r.out.find("inf"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"rmse\": null"), std::string::npos) << r.out;
}

// ---------------------------------------------------------------- readers' limits

TEST(ReaderLimits, MrclamBarcodeOutOfIntRangeIsRefused) {
  const std::string d = test::tempDir("mr-barcode");
  write(d + "/Barcodes.dat", "1 5\n2 14\n6 63\n7 81\n");
  write(d + "/Landmark_Groundtruth.dat", "6 1.0 2.0 0.001 0.001\n7 3.0 -1.0 0 0\n");
  write(d + "/Robot1_Groundtruth.dat", "100.0 0 0 0\n102.0 0.2 0 0\n");
  write(d + "/Robot1_Odometry.dat", "100.0 0.1 0\n101.0 0.1 0\n102.0 0 0\n");
  write(d + "/Robot1_Measurement.dat", "100.2 63 2.0 0.5\n100.4 4294967386 2.0 0.5\n");
  test::expectError([&] { readMrclam(d, 1); }, "Robot1_Measurement.dat:2: barcode 4294967386");
  // A stamp 10^9 s ahead: refused before the frames are made (it would be 5e9 frames).
  write(d + "/Robot1_Measurement.dat", "100.2 63 2.0 0.5\n");
  write(d + "/Robot1_Odometry.dat", "100.0 0.1 0\n101.0 0.1 0\n1000000102.0 0 0\n");
  test::expectError([&] { readMrclam(d, 1); }, "Robot1_Odometry.dat: lines 1 and 3");
  DatasetOptions rate;
  rate.data_frames = "rate";
  test::expectError([&] { readMrclam(d, 1, rate); }, "above the limit of 5000000");
}

TEST(ReaderLimits, CarmenRateModeFrameCountIsBounded) {
  const std::string dir = test::tempDir("carmen-limit");
  const std::string p = dir + "/run.log";
  write(p, "ODOM 1.0 2.0 0.0 0.1 0 0 100.0 host 100.0\n"
           "ODOM 1.1 2.0 0.0 0.1 0 0 100.1 host 100.1\n"
           "ODOM 1.2 2.0 0.0 0.1 0 0 1000000100.2 host 100.2\n");
  DatasetOptions rate;
  rate.data_frames = "rate";
  test::expectError([&] { readCarmenLog(p, rate); }, "run.log: lines 1 and 3");
  EXPECT_EQ(readCarmenLog(p)->size(), 3u);  // one frame per ODOM line is fine
}

// ---------------------------------------------------------------- fuzz findings

// fuzz_camera_yaml: an opencv-matrix whose "rows" is a string made OpenCV allocate tens of GB
// (an ASan out-of-memory abort) before it found the data short. The header is checked first.
TEST(FuzzFindings, OpenCvMatrixHeaderIsCheckedBeforeReading) {
  const std::string dir = test::tempDir("fuzz-camera");
  const std::string head = "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n";
  const std::string dist = "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n"
                           "   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0. ]\n";
  const struct {
    const char* matrix;
    const char* expected;
  } cases[] = {
      {"   rows: ncv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0. ]\n",
       "'camera_matrix.rows' must be an integer in [1, 64]"},
      {"   rows: 100000\n   cols: 100000\n   dt: d\n   data: [ 1. ]\n",
       "'camera_matrix.rows' must be an integer in [1, 64]"},
      {"   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 3. ]\n",
       "'camera_matrix.data' must be a list of rows x cols numbers"},
  };
  for (const auto& c : cases) {
    const std::string p = dir + "/camera.yaml";
    write(p, head + "camera_matrix: !!opencv-matrix\n" + c.matrix + dist);
    test::expectError([&] { PinholeCamera::readOpenCvCalibration(p); }, c.expected);
    test::expectError([&] { readCameraCalibration(p); }, c.expected);
  }
}

// fuzz_calibration: a malformed ROS YAML key made OpenCV's parser throw std::length_error,
// which escaped as std::terminate. Every standard exception is now the file's Error.
TEST(FuzzFindings, CalibrationYamlStdExceptionsAreOurErrors) {
  const std::string p = test::tempDir("fuzz-calibration") + "/camera.yaml";
  write(p,
      "image_width: 640\n"
      "image_height: 480\n"
      "camera\177name: narrow_stereo\n"
      "camera_matrix:\n"
      "  r&ws:resolution 3\n"
      "  : narrow_stereo\n"
      "camera_madata: [500.0,001, 0.0]\n"
      "re  data: [500.0,001, 0.0]\n"
      "rectification_matrix:\n"
      "  rows:\342\314\365\337\337\234\220\223s: 3\n"
      "  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n"
      "projection_\n"
      "  data: [500.0, 0.0, 320.0, 0.0, 0., 500.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0]\n");
  test::expectError([&] { readCameraCalibration(p); }, "camera.yaml: not a readable ros calibration");
  // fuzz_camera_yaml: an empty key ("   : 3") in an OpenCV file, the same exception.
  write(p,
      "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
      "   rows: 3\n   : 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
      "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   d   dt: d\n"
      "   data: [ -0.1, 0.01, 0., 0., 0. ]\n");
  test::expectError([&] { PinholeCamera::readOpenCvCalibration(p); },
                    "camera.yaml: not a readable OpenCV calibration");
}

// fuzz_calibration: OpenCV 4.6's YAML reader never returns on a document whose first key is
// indented and followed by lines at a smaller indent (a hang, minimised from the fuzzer's
// input). Such a file is refused before OpenCV reads it, with its line, in every dialect and
// through both entry points; a normal file with indented nested keys still reads.
TEST(FuzzFindings, IndentedFirstKeyIsRefusedBeforeOpenCvLoopsForEver) {
  const std::string p = test::tempDir("fuzz-calibration-hang") + "/camera.yaml";
  // Each hangs OpenCV when given to it directly; the comments make them EuRoC, ROS and OpenCV
  // files for readCameraCalibration's detection.
  for (const char* text : {"%YAML:1.\n s:-,\n0\nr\n# intrinsics resolution\n",
                           "%YAML:1.0\n# camera_matrix\n s: -,\n0\nr",
                           "%YAML:1.0\n# opencv-matrix\n---\n s:-,\n0\nrr",
                           // fuzz_camera_yaml: the key on the "---" line.
                           "%YAML:1.\n# opencv-matrix\n---L:.\n--!-\n "}) {
    write(p, text);
    test::expectError([&] { readCameraCalibration(p); }, "camera.yaml:");
    test::expectError([&] { readCameraCalibration(p); }, "the first key is indented");
    test::expectError([&] { PinholeCamera::readOpenCvCalibration(p); }, "the first key is indented");
  }
  write(p, "%YAML:1.0\n# c\n\n   s: 1\n");
  test::expectError([&] { PinholeCamera::readOpenCvCalibration(p); }, "camera.yaml:4: the first key");
  write(p,
        "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
        "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
        "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
        "   data: [ -0.1, 0.01, 0., 0., 0. ]\n");
  EXPECT_EQ(PinholeCamera::readOpenCvCalibration(p).fx, 500.0);
}

// fuzz_sweep: a spec whose cross product is 10^11 runs was expanded in memory (a timeout and
// gigabytes), and seeds {"from": 2^63 - 1, "count": 2} overflowed a signed integer (UBSan).
// fuzz_sweep: a number outside a double's range inside the spec ("1012E1013") made nlohmann
// throw out_of_range.406, which escaped as std::terminate; a value of the wrong type read by an
// accessor likewise. Both are the spec's Error now, and so for a run's result.json.
TEST(FuzzFindings, SweepSpecAndResultJsonExceptionsAreOurErrors) {
  test::expectError(
      [] {
        parseSweepSpec("{\"format\":\"monoscope-sweep\",\"version\":1,\"subcommand\":"
                       "\"localize\",\"datasets\":[\"a\"],\"grid\":{\"mcl_particles\":[1012E1013]}}",
                       "spec.json", ".");
      },
      "spec.json: ");
  test::expectError([] { parseSweepSpec("{\"format\":5}", "spec.json", "."); }, "spec.json: ");
  const std::string p = test::tempDir("fuzz-sweep-result") + "/result.json";
  write(p, "{\"format\":\"monoscope-sweep-result\",\"version\":1e400}");
  test::expectError([&] { readSweepResult(p); }, "result.json: ");
}

TEST(FuzzFindings, SweepSpecRunCountAndSeedRangeAreChecked) {
  std::string grid;
  for (const char* n : {"mcl_particles", "alpha_rot", "alpha_for"}) {
    grid += std::string(grid.empty() ? "" : ",") + "\"" + n + "\": [";
    for (int i = 1; i <= 100; ++i)
      grid += (i > 1 ? "," : "") + (n[0] == 'm' ? std::to_string(1000 + i) : std::to_string(0.01 * i));
    grid += "]";
  }
  const std::string head =
      R"({"format": "monoscope-sweep", "version": 1, "subcommand": "localize", "datasets": ["a"], )";
  test::expectError(
      [&] { parseSweepSpec(head + "\"grid\": {" + grid + R"(}, "seeds": [1]})", "spec.json", "/tmp"); },
      "spec.json: grid: the sweep has more than 100000 runs");
  test::expectError(
      [&] { parseSweepSpec(head + R"("seeds": {"from": 0, "count": 100000}, "grid": {"alpha_rot": [0.1, 0.2]}})", "spec.json", "/tmp"); },
      "spec.json: grid: the sweep has more than 100000 runs");
  test::expectError(
      [&] { parseSweepSpec(head + R"("seeds": {"from": 9223372036854775807, "count": 2}})", "spec.json", "/tmp"); },
      "spec.json: seeds.from");
  // At the bound: one configuration, 100000 seeds.
  EXPECT_EQ(expandSweep(parseSweepSpec(head + R"("seeds": {"from": 0, "count": 100000}})", "spec.json", "/tmp")).size(),
            100000u);
}

// ---------------------------------------------------------------- bounded work

// The issue's out-of-memory case (slam_particles=100000 slam_hyp_count=100000
// slam_candidates=particle) is refused by the parameter check, naming the parameters and the
// rule, before any filter allocates; the same product in shared mode is fine.
TEST(BoundedWork, SlamHypothesisProductsAreCheckedBeforeAllocating) {
  ParamSet p;
  std::string why;
  ASSERT_TRUE(p.set("slam_particles", 100000.0, &why)) << why;
  ASSERT_TRUE(p.set("slam_hyp_count", 100000.0, &why)) << why;
  ASSERT_TRUE(p.set("slam_init_min_hyps", 20.0, &why)) << why;
  EXPECT_TRUE(p.validate(&why)) << why;  // shared: 10^5 hypotheses a candidate
  ASSERT_TRUE(p.setText("slam_candidates", "particle", &why)) << why;
  EXPECT_FALSE(p.validate(&why));
  for (const char* w : {"slam_particles x slam_hyp_count", "slam_candidates = particle", "20000000"})
    EXPECT_NE(why.find(w), std::string::npos) << why;
  SlamOptions o = SlamOptions::fromParams(p);
  EXPECT_THROW(SlamFilter(o, MotionOptions{}, 1), Error);
  o.slam_particles = 200;  // 2 x 10^7: at the bound
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.slam_candidates = "shared";
  o.slam_camera_new_max = 1000;  // 10^8 hypotheses in one camera frame's new candidates
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("slam_camera_new_max x slam_hyp_count"), std::string::npos) << why;
  // The CLI refuses the parameters (a usage error, exit 2) before it reads the log.
  const std::string dir = test::tempDir("bounded-slam");
  const test::CommandResult r = test::runCommand(
      test::cliPath() + " slam --demo --set slam_particles=100000 --set slam_hyp_count=100000 "
      "--set slam_candidates=particle --out " + dir + "/out");
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("slam_particles x slam_hyp_count"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// ---------------------------------------------------------------- cancellation

// The runners' per-frame callback ends a run at a frame boundary: the summary says it stopped
// and holds the frames done, which are those of a run to the end (same seed, same bits).
TEST(Cancellation, RunnersStopAfterTheFrameTheCallbackStops) {
  SyntheticLogOptions so;
  so.duration_s = 20.0;
  const auto d = makeSyntheticBearingLog(so);
  ParamSet p;
  p.setOrThrow("mcl_kld_min_particles", 100.0);
  p.setOrThrow("mcl_particles", 300.0);
  p.setOrThrow("slam_particles", 20.0);
  const std::size_t stopAt = 7;  // frame index whose callback stops the run

  MclLocalizer all(*d, p, false), part(*d, p, false);
  const MclRunSummary full = runLocalization(all);
  EXPECT_FALSE(full.stopped);
  EXPECT_EQ(full.frames, d->size());
  const MclRunSummary cut = runLocalization(part, [&](const MclFrameResult& r) {
    return r.frame == stopAt ? RunControl::Stop : RunControl::Continue;
  });
  EXPECT_TRUE(cut.stopped);
  ASSERT_EQ(cut.frames, stopAt + 1);
  ASSERT_EQ(cut.estimate.size(), stopAt + 1);
  for (std::size_t k = 0; k <= stopAt; ++k) {
    EXPECT_EQ(cut.estimate[k].x, full.estimate[k].x) << k;
    EXPECT_EQ(cut.estimate[k].beta, full.estimate[k].beta) << k;
  }
  EXPECT_FALSE(part.done());

  SlamRunner sAll(*d, p), sPart(*d, p);
  std::vector<SlamLandmark> mapAtStop;
  const SlamRunSummary sFull = runSlam(sAll);
  EXPECT_FALSE(sFull.stopped);
  EXPECT_EQ(sFull.frames, d->size());
  const SlamRunSummary sCut = runSlam(sPart, [&](const SlamFrameResult& r) {
    if (r.frame != stopAt) return RunControl::Continue;
    mapAtStop = r.map;
    return RunControl::Stop;
  });
  EXPECT_TRUE(sCut.stopped);
  EXPECT_EQ(sCut.frames, stopAt + 1);
  ASSERT_EQ(sCut.mean_track.size(), stopAt + 1);
  EXPECT_EQ(sCut.best_path.size(), stopAt + 1);
  EXPECT_EQ(sCut.map.size(), mapAtStop.size());
  for (std::size_t k = 0; k <= stopAt; ++k)
    EXPECT_EQ(sCut.mean_track[k].pose.x, sFull.mean_track[k].pose.x) << k;
  EXPECT_FALSE(sPart.done());
  // Stopping on the last frame is no stop: the run is complete.
  SlamRunner sLast(*d, p);
  const std::size_t last = d->size() - 1;
  const SlamRunSummary sEnd = runSlam(sLast, [&](const SlamFrameResult& r) {
    return r.frame == last ? RunControl::Stop : RunControl::Continue;
  });
  EXPECT_FALSE(sEnd.stopped);
  EXPECT_EQ(sEnd.frames, d->size());
}

// ---------------------------------------------------------------- signals

namespace {

// Starts `argv` with stdout and stderr to files; returns its pid.
pid_t spawn(const std::vector<std::string>& argv, const std::string& out, const std::string& err) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  return pid;
}

// Waits until `path` contains `text` (the child printed progress); no wall-clock assertion:
// the wait ends when the text appears or the child exits.
bool waitForText(pid_t pid, const std::string& path, const std::string& text, int* status) {
  for (;;) {
    if (test::readFile(path).find(text) != std::string::npos) return true;
    const pid_t w = ::waitpid(pid, status, WNOHANG);
    if (w == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void checkStoppedRun(const std::string& cmd, int sig, int expectedStatus,
                     const std::vector<std::string>& files) {
  const std::string dir = test::tempDir("sig-" + cmd);
  const std::string out = dir + "/out";
  std::vector<std::string> argv = {test::cliPath(), cmd, "--demo", "--out", out};
  if (cmd == "slam")
    for (const char* s : {"--set", "slam_particles=200"}) argv.push_back(s);
  else
    for (const char* s : {"--set", "mcl_particles=20000"}) argv.push_back(s);
  const pid_t pid = spawn(argv, dir + "/stdout", dir + "/stderr");
  ASSERT_GT(pid, 0);
  int status = 0;
  // The first progress line ("5%") means the run is under way, well before its end.
  ASSERT_TRUE(waitForText(pid, dir + "/stderr", "% (", &status))
      << "the run ended before it printed progress: " << test::readFile(dir + "/stderr");
  ::kill(pid, sig);
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), expectedStatus) << test::readFile(dir + "/stderr");
  const std::string summary = test::readFile(out + "/summary.txt");
  EXPECT_EQ(summary.rfind("partial: stopped by", 0), 0u) << summary;
  EXPECT_NE(test::readFile(dir + "/stdout").find("partial: stopped by"), std::string::npos);
  // Every output is there and complete for the frames done: as many rows as frames.
  const auto pos = summary.find("after frame ");
  ASSERT_NE(pos, std::string::npos) << summary;
  const std::size_t done = std::stoul(summary.substr(pos + 12));
  EXPECT_GT(done, 0u);
  EXPECT_LT(done, 601u);
  for (const auto& f : files) EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  EXPECT_EQ(lineCount(test::readFile(out + "/frames.csv")), done + 1) << "header + one per frame";
  const std::string traj = cmd == "slam" ? "/mean.tum" : "/trajectory.tum";
  EXPECT_EQ(readTrajectory(out + traj).size(), done);
  ParamSet p;
  p.load(out + "/params.json");
  // No temporaries left behind.
  for (const auto& n : namesIn(out))
    EXPECT_TRUE(n[0] != '.' || n == ".monoscope-run") << "left behind: " << n;
}

}  // namespace

TEST(CliSignals, SigintStopsLocalizeAtAFrameBoundary) {
  checkStoppedRun("localize", SIGINT, 130, {"trajectory.tum", "frames.csv", "params.json"});
}

TEST(CliSignals, SigtermStopsSlamAtAFrameBoundary) {
  checkStoppedRun("slam", SIGTERM, 143,
                  {"best.tum", "mean.tum", "map.txt", "frames.csv", "params.json"});
}

TEST(CliSignals, ASecondSigintStopsAtOnce) {
  const std::string dir = test::tempDir("sig-twice");
  // Frames of a few hundred ms (100000 particles): the second signal comes mid-frame.
  const pid_t pid = spawn({test::cliPath(), "slam", "--demo", "--set", "slam_particles=100000",
                           "--out", dir + "/out"},
                          dir + "/stdout", dir + "/stderr");
  ASSERT_GT(pid, 0);
  int status = 0;
  ASSERT_TRUE(waitForText(pid, dir + "/stderr", "% (", &status));
  ::kill(pid, SIGINT);
  ASSERT_TRUE(waitForText(pid, dir + "/stderr", "stopping at the next frame boundary", &status));
  ::kill(pid, SIGINT);
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  // The first stop may finish its frame and exit before the second signal is delivered (a
  // fast frame, a loaded machine): then there was no second signal to honour.
  if (WIFEXITED(status) && WEXITSTATUS(status) == 130)
    GTEST_SKIP() << "the run stopped at its frame boundary before the second SIGINT arrived";
  ASSERT_TRUE(WIFSIGNALED(status)) << "exited with " << WEXITSTATUS(status);
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  // Nothing half-written: frames.csv is either not there (the signal came before the files
  // were committed) or complete (it came while the later files were written).
  if (fs::exists(dir + "/out/frames.csv")) {
    std::ifstream f(dir + "/out/frames.csv");
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    ASSERT_FALSE(text.empty());
    EXPECT_EQ(text.back(), '\n');
    std::istringstream lines(text);
    std::string line;
    std::getline(lines, line);
    const auto fields = std::count(line.begin(), line.end(), ',');
    while (std::getline(lines, line)) EXPECT_EQ(std::count(line.begin(), line.end(), ','), fields);
  }
}

TEST(ReaderLimits, NativeLogImagesMustFitTheCamera) {
  const std::string dir = test::tempDir("native-size");
  write(dir + "/manifest.txt",
        "format monoscope-log\nversion 1\nname size test\nunits m rad s\ncamera_width 32\n"
        "camera_height 24\ncamera_fx 30\ncamera_fy 30\ncamera_cx 15.5\ncamera_cy 11.5\n");
  write(dir + "/odometry.txt", "0.0 0 0 0\n0.1 0 0.1 0\n");
  write(dir + "/images.txt", "0.0 a.png\n0.1 a.png\n");
  cv::imwrite(dir + "/a.png", cv::Mat(12, 16, CV_8UC1, cv::Scalar(100)));
  test::expectError([&] { readNativeLog(dir); }, "images.txt:1:");
  test::expectError([&] { readNativeLog(dir); }, "16x12 pixels, but the camera is 32x24");
  cv::imwrite(dir + "/a.png", cv::Mat(24, 32, CV_8UC1, cv::Scalar(100)));
  EXPECT_EQ(readNativeLog(dir)->size(), 2u);
}
