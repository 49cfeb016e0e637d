// libFuzzer target: a TUM RGB-D folder (rgb.txt, then groundtruth.txt after a "---8<---"
// line), and the same bytes as a trajectory file (readTrajectory: TUM, native or KITTI rows).
#include "fuzz_common.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"
#include "monoscope/evaluation.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace monoscope::fuzz;
  const auto parts = splitParts(data, size, 2);
  writeScratch("rgb.txt", parts[0]);
  const std::string gt = writeScratch("groundtruth.txt", parts[1]);
  try {
    monoscope::readTumRgbd(scratchDir());
  } catch (const monoscope::Error&) {
  }
  const std::string all = writeScratch("trajectory.txt", std::string(reinterpret_cast<const char*>(data), size));
  for (const std::string& p : {gt, all}) {
    try {
      monoscope::readTrajectory(p);
    } catch (const monoscope::Error&) {
    }
  }
  return 0;
}
