// See yaml_layout.h.
#include "yaml_layout.h"

#include <algorithm>
#include <fstream>

#include "monoscope/error.h"

namespace monoscope::detail {

void checkYamlTopLevelLayout(const std::string& path, const std::string& text) {
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || text[first] == '<' || text[first] == '{') return;
  std::size_t pos = 0;
  long line = 0;
  while (pos < text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string l = text.substr(pos, end - pos);
    ++line;
    pos = end + 1;
    std::size_t c = l.find_first_not_of(" \t\r");
    if (c == std::string::npos || l[c] == '#' || (c == 0 && l[0] == '%')) continue;
    if (c == 0 && l.rfind("---", 0) == 0) {
      // A document start: content on the same line ("---key: 1") starts indented too.
      c = l.find_first_not_of(" \t\r", 3);
      if (c == std::string::npos || l[c] == '#') continue;
    }
    if (c > 0)
      throw Error(fileLineMessage(path, line,
                                  "the first key is indented: a calibration file's top-level "
                                  "keys start in the first column"));
    return;
  }
}

void checkYamlTopLevelLayoutOfFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;  // the caller reports a file it cannot open
  std::string text(1 << 20, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  checkYamlTopLevelLayout(path, text);
}

}  // namespace monoscope::detail
