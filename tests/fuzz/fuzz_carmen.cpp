// libFuzzer target: CARMEN logs, in both frame modes.
#include "fuzz_common.h"
#include "monoscope/dataset.h"
#include "monoscope/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string p = monoscope::fuzz::writeScratch(
      "run.log", std::string(reinterpret_cast<const char*>(data), size));
  for (const char* mode : {"measurements", "rate"}) {
    monoscope::DatasetOptions o;
    o.data_frames = mode;
    try {
      monoscope::readCarmenLog(p, o);
    } catch (const monoscope::Error&) {
    }
  }
  return 0;
}
