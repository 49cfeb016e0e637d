// libFuzzer target: a KITTI raw drive (readKittiRaw, through openDataset): image_00's
// timestamps.txt, oxts/timestamps.txt, calib_cam_to_cam.txt and OXTS samples 0, 1 and 2
// (oxts/data/%010d.txt), separated by "---8<---" lines; an empty sample part leaves that file
// absent. image_00/data holds frames 0..7 (empty files: the reader only checks they exist).
#include <cstdio>

#include "fuzz_common.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace monoscope::fuzz;
  static const bool images = [] {
    for (int k = 0; k < 8; ++k) {
      char name[64];
      std::snprintf(name, sizeof name, "drive/image_00/data/%010d.png", k);
      writeScratch(name, "");
    }
    return true;
  }();
  (void)images;
  const auto parts = splitParts(data, size, 6);
  writeScratch("drive/image_00/timestamps.txt", parts[0]);
  writeScratch("drive/oxts/timestamps.txt", parts[1]);
  writeScratch("drive/calib_cam_to_cam.txt", parts[2]);
  for (int i = 0; i < 3; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "drive/oxts/data/%010d.txt", i);
    const std::string& part = parts[static_cast<std::size_t>(3 + i)];
    if (part.empty())
      removeScratch(name);
    else
      writeScratch(name, part);
  }
  try {
    auto d = monoscope::openDataset(scratchDir() + "/drive");
    for (std::size_t k = 0; k < d->size(); ++k) (void)d->frame(k);
  } catch (const monoscope::Error&) {
  }
  return 0;
}
