// monoscope-cli features and features-eval.
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "monoscope/features.h"
#include "test_support.h"

using monoscope::test::cliPath;
using monoscope::test::runCommand;

namespace {
// A 512x384 photograph: enough keypoints for every extractor, quick to process.
const std::string kGraf = "/usr/share/doc/opencv-doc/examples/data/box_in_scene.png";

TEST(CliFeatures, WritesKeypointsAndDescriptorsAndPrintsCountAndTime) {
  if (!std::ifstream(kGraf).good()) GTEST_SKIP() << kGraf << " not installed";
  const std::string dir = monoscope::test::tempDir("cli_features");
  for (const std::string d : {"surf", "usurf", "sift", "orb", "akaze"}) {
    const std::string out = dir + "/" + d + ".yml";
    const auto r = runCommand(cliPath() + " features --detector " + d + " " + kGraf + " --out " + out);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find("keypoints"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(" ms"), std::string::npos) << r.out;
    cv::FileStorage fs(out, cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened());
    std::vector<cv::KeyPoint> kps;
    cv::read(fs["keypoints"], kps);
    cv::Mat desc;
    fs["descriptors"] >> desc;
    ASSERT_GT(kps.size(), 100u) << d;
    EXPECT_EQ(desc.rows, static_cast<int>(kps.size())) << d;
    EXPECT_NE(r.out.find(std::to_string(kps.size()) + " keypoints"), std::string::npos) << r.out;
    if (d == "surf" || d == "usurf") {
      EXPECT_EQ(desc.cols, 64);
      EXPECT_TRUE(kps[0].class_id == 1 || kps[0].class_id == -1);
    }
  }
  // --set reaches the extractor.
  const auto a = runCommand(cliPath() + " features --detector surf --set surf_hessian_threshold=5000 " +
                            kGraf + " --out " + dir + "/few.yml");
  ASSERT_EQ(a.exitCode, 0) << a.err;
  EXPECT_LT(monoscope::readFeatures(dir + "/few.yml").keypoints.size(),
            monoscope::readFeatures(dir + "/surf.yml").keypoints.size());
  const auto x = runCommand(cliPath() + " features --detector surf --set surf_extended=true " +
                            kGraf + " --out " + dir + "/ext.yml");
  ASSERT_EQ(x.exitCode, 0) << x.err;
  EXPECT_EQ(monoscope::readFeatures(dir + "/ext.yml").descriptors.cols, 128);
}

TEST(CliFeatures, BadArgumentsAndBadFiles) {
  const std::string dir = monoscope::test::tempDir("cli_features_bad");
  auto r = runCommand(cliPath() + " features --detector brisk " + kGraf + " --out " + dir + "/a.yml");
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("surf|usurf|sift|orb|akaze"), std::string::npos) << r.err;
  r = runCommand(cliPath() + " features --detector surf " + kGraf);
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  r = runCommand(cliPath() + " features --detector surf " + dir + "/none.png --out " + dir + "/a.yml");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("none.png"), std::string::npos) << r.err;
  std::ofstream(dir + "/notimage.png") << "hello";
  r = runCommand(cliPath() + " features " + dir + "/notimage.png --out " + dir + "/a.yml");
  EXPECT_EQ(r.exitCode, 1);
  r = runCommand(cliPath() + " features --set surf_octaves=9 " + kGraf + " --out " + dir + "/a.yml");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("surf_octaves"), std::string::npos) << r.err;
}

TEST(CliFeaturesEval, PrintsTheTables) {
  MONOSCOPE_REQUIRE_SHARED_DATA("oxford/bikes/H1to2p");
  const auto r = runCommand(cliPath() + " features-eval --data " + monoscope::test::sharedDataDir() +
                            "/oxford --pairs bikes:2 --detectors surf,orb");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("| pair | SURF | ORB |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| bikes 1-2 |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Matching score"), std::string::npos) << r.out;
  const auto bad = runCommand(cliPath() + " features-eval --pairs bikes:9");
  EXPECT_EQ(bad.exitCode, 2);
}

}  // namespace
