// libFuzzer target: sweep specs (parseSweepSpec, then expandSweep and every run's command
// line), and the same bytes as a run's result.json (readSweepResult) and as a CSV table
// (readCsv).
#include "fuzz_common.h"
#include "monoscope/error.h"
#include "monoscope/sweep.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace monoscope::fuzz;
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const monoscope::SweepSpec spec = monoscope::parseSweepSpec(bytes, "spec.json", scratchDir());
    for (const auto& run : monoscope::expandSweep(spec))
      (void)monoscope::sweepRunArgv(spec, run, "", scratchDir() + "/out");
  } catch (const monoscope::Error&) {
  }
  const std::string p = writeScratch("result.json", bytes);
  try {
    monoscope::readSweepResult(p);
  } catch (const monoscope::Error&) {
  }
  const std::string c = writeScratch("table.csv", bytes);
  try {
    monoscope::readCsv(c);
  } catch (const monoscope::Error&) {
  }
  return 0;
}
