// A guard in front of OpenCV's YAML reader (cv::FileStorage), which never returns on some
// malformed layouts: OpenCV 4.6 loops for ever on a document whose first key is indented and
// is followed by lines at a smaller indent (e.g. "%YAML:1.0\n s: -,\n0\nr", found by
// fuzz_calibration), or whose first key follows "---" on the same line ("---L:.\n--!-\n ",
// found by fuzz_camera_yaml). Calibration files (OpenCV, ROS camera_calibration, EuRoC
// sensor.yaml) start their top-level keys in the first column of their own line, so anything
// else is refused here, with the file and line, before OpenCV sees the text.
#pragma once

#include <string>

namespace monoscope::detail {

// Throws Error("path:line: ...") when `text` is YAML (not XML or JSON, which OpenCV detects by
// their first character) and its first content (after blank lines, comments, "%" directives and
// bare "---" lines) does not start in the first column of its line.
void checkYamlTopLevelLayout(const std::string& path, const std::string& text);

// The same for a file: reads at most its first 1 MiB (the first content line is all it needs).
void checkYamlTopLevelLayoutOfFile(const std::string& path);

}  // namespace monoscope::detail
