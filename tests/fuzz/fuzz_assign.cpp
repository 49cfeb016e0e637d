// libFuzzer target: `assign` cost matrices (readCostMatrixText), solved when small.
#include "fuzz_common.h"
#include "monoscope/assignment.h"
#include "monoscope/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string p = monoscope::fuzz::writeScratch(
      "costs.txt", std::string(reinterpret_cast<const char*>(data), size));
  try {
    const monoscope::CostMatrix c = monoscope::readCostMatrixText(p);
    if (c.rows() * c.cols() <= 4096) monoscope::solveAssignment(c, monoscope::AssignmentOptions{});
  } catch (const monoscope::Error&) {
  }
  return 0;
}
