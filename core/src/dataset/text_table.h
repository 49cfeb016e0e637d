// Reading whitespace-separated text logs, the way every reader does: '#' comments and blank
// lines skipped; numbers checked (finite, fully parsed); errors as "file:line: what".
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace monoscope::detail {

struct TextRow {
  long line = 0;                    // 1-based line number in the file
  std::vector<std::string> fields;  // whitespace-separated
  bool unterminated = false;        // the file's last line, without a final newline
};

struct TextTableOptions {
  std::size_t min_fields = 1;  // fewer fields: a malformed line (or a truncated last line)
  std::size_t max_fields = 0;  // 0: any number
  bool strict = false;         // refuse a truncated last line instead of dropping it
  char comment = '#';
};

// Reads every non-comment line. A line with the wrong number of fields throws, except the last
// line of a file that does not end in a newline and has too few fields: that is a truncated
// file, and the line is dropped with a warning (or throws when strict). Throws Error when the
// file cannot be opened.
std::vector<TextRow> readTextTable(const std::string& path, const TextTableOptions& o,
                                   std::vector<std::string>* warnings);

// Field i of a row as a finite double / an integer; throws "file:line: ..." otherwise.
double fieldNumber(const std::string& path, const TextRow& r, std::size_t i, const char* what);
long long fieldInteger(const std::string& path, const TextRow& r, std::size_t i, const char* what);

// Throws "file:line: timestamp t goes backwards (previous t0 at line L)" when t < prev.
// `strictlyIncreasing` also refuses equal times.
void checkTimeOrder(const std::string& path, long line, double t, double prevT, long prevLine,
                    bool strictlyIncreasing);

// A log's time column read row by row: field 0 of each row as a finite time, checked to rise
// against the row before (checkTimeOrder; strictlyIncreasing also refuses equal times).
class TimeColumn {
 public:
  TimeColumn(std::string path, bool strictlyIncreasing)
      : path_(std::move(path)), strict_(strictlyIncreasing) {}
  double read(const TextRow& r);

 private:
  std::string path_;
  bool strict_ = false;
  double prevT_ = 0.0;
  long prevLine_ = 0;
};

// Whole-file helpers.
bool fileExists(const std::string& path);
std::string joinPath(const std::string& dir, const std::string& rel);  // rel absolute: rel

}  // namespace monoscope::detail
