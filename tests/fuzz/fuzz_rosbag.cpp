// libFuzzer target: a ROS 1 bag (readRosbag through openDataset): the input is the bag file
// (a missing "#ROSBAG V2.0" line is supplied, so the mutations reach the records); every
// frame's image is then read, as the GUI would.
#include <string>

#include "fuzz_common.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace monoscope::fuzz;
  static const std::string kMagic = "#ROSBAG V2.0\n";
  std::string bytes(reinterpret_cast<const char*>(data), size);
  if (bytes.compare(0, kMagic.size(), kMagic) != 0) bytes.insert(0, kMagic);
  const std::string path = writeScratch("input.bag", bytes);
  monoscope::DatasetOptions o;
  o.data_odometry_from_truth = size % 2 == 1;  // both ways, chosen by the input
  try {
    auto d = monoscope::openDataset(path, o);
    for (std::size_t k = 0; k < d->size(); ++k) {
      try {
        (void)d->image(k);
      } catch (const monoscope::Error&) {
      }
    }
  } catch (const monoscope::Error&) {
  }
  return 0;
}
