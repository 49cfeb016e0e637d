// libFuzzer target: an MRCLAM folder (Barcodes, landmarks, robot 1's ground truth, odometry
// and measurements, separated by "---8<---" lines), in both frame modes.
#include "fuzz_common.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace monoscope::fuzz;
  const auto parts = splitParts(data, size, 5);
  const char* names[] = {"Barcodes.dat", "Landmark_Groundtruth.dat", "Robot1_Groundtruth.dat",
                         "Robot1_Odometry.dat", "Robot1_Measurement.dat"};
  for (int i = 0; i < 5; ++i) writeScratch(names[i], parts[static_cast<std::size_t>(i)]);
  for (const char* mode : {"measurements", "rate"}) {
    monoscope::DatasetOptions o;
    o.data_frames = mode;
    try {
      monoscope::readMrclam(scratchDir(), 1, o);
    } catch (const monoscope::Error&) {
    }
  }
  return 0;
}
