// libFuzzer target: a native log folder (manifest, odometry, bearings, ground truth and
// landmarks, separated by "---8<---" lines; no images: those are files of their own).
#include "fuzz_common.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace monoscope::fuzz;
  const auto parts = splitParts(data, size, 5);
  const char* names[] = {"manifest.txt", "odometry.txt", "bearings.txt", "groundtruth.txt",
                         "landmarks.txt"};
  for (int i = 0; i < 5; ++i) writeScratch(names[i], parts[static_cast<std::size_t>(i)]);
  try {
    auto d = monoscope::readNativeLog(scratchDir());
    for (std::size_t k = 0; k < d->size(); ++k) (void)d->frame(k);
  } catch (const monoscope::Error&) {
  }
  return 0;
}
