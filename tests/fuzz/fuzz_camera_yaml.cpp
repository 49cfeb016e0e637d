// libFuzzer target: OpenCV camera calibration files (PinholeCamera::readOpenCvCalibration), as
// YAML, and the same bytes as XML and JSON (OpenCV picks the parser by the extension).
#include "fuzz_common.h"
#include "monoscope/camera.h"
#include "monoscope/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  for (const char* name : {"camera.yaml", "camera.xml", "camera.json"}) {
    const std::string p = monoscope::fuzz::writeScratch(name, bytes);
    try {
      monoscope::PinholeCamera::readOpenCvCalibration(p);
    } catch (const monoscope::Error&) {
    }
  }
  return 0;
}
