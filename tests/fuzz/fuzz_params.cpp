// libFuzzer target: parameter files (ParamSet::fromJson).
#include "fuzz_common.h"
#include "monoscope/error.h"
#include "monoscope/params.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  monoscope::ParamSet p;
  try {
    p.fromJson(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
  } catch (const monoscope::Error&) {
  }
  return 0;
}
