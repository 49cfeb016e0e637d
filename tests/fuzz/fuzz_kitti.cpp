// libFuzzer target: a KITTI odometry sequence (readKittiOdometry): calib.txt, times.txt and
// the poses file, separated by "---8<---" lines; an empty poses part leaves the poses file
// absent. The folder holds frames 0..7's images (16 x 12 grey PNGs), so times.txt may list up
// to 8 frames with images; read with and without data_odometry_from_truth.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fuzz_common.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace monoscope::fuzz;
  static const bool images = [] {
    writeScratch("dataset/sequences/00/image_0/.keep", "");
    const cv::Mat img(12, 16, CV_8UC1, cv::Scalar(128));
    for (int k = 0; k < 8; ++k) {
      char name[64];
      std::snprintf(name, sizeof name, "/dataset/sequences/00/image_0/%06d.png", k);
      if (!cv::imwrite(scratchDir() + name, img)) std::abort();
    }
    return true;
  }();
  (void)images;
  const auto parts = splitParts(data, size, 3);
  writeScratch("dataset/sequences/00/calib.txt", parts[0]);
  writeScratch("dataset/sequences/00/times.txt", parts[1]);
  if (parts[2].empty())
    removeScratch("dataset/poses/00.txt");
  else
    writeScratch("dataset/poses/00.txt", parts[2]);
  for (const bool fromTruth : {false, true}) {
    monoscope::DatasetOptions o;
    o.data_odometry_from_truth = fromTruth;
    try {
      auto d = monoscope::readKittiOdometry(scratchDir() + "/dataset/sequences/00", o);
      for (std::size_t k = 0; k < d->size(); ++k) (void)d->frame(k);
    } catch (const monoscope::Error&) {
    }
  }
  return 0;
}
