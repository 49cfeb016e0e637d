// TEMPORARY: readers still being written on branch data.
#include "monoscope/dataset.h"
#include "monoscope/error.h"
namespace monoscope {
std::unique_ptr<Dataset> readNativeLog(const std::string& dir, const DatasetOptions&) {
  throw Error(dir + ": native reader not yet available on this branch");
}
void writeNativeLog(const Dataset&, const std::string& dir) {
  throw Error(dir + ": native writer not yet available on this branch");
}
std::unique_ptr<Dataset> readTumRgbd(const std::string& dir, const DatasetOptions&) {
  throw Error(dir + ": TUM reader not yet available on this branch");
}
std::unique_ptr<Dataset> readCarmenLog(const std::string& path, const DatasetOptions&) {
  throw Error(path + ": CARMEN reader not yet available on this branch");
}
}  // namespace monoscope
