// libFuzzer target: camera calibration files by content (readCameraCalibration): OpenCV
// FileStorage, ROS camera_calibration YAML, EuRoC sensor.yaml, KITTI calib.txt and
// calib_cam_to_cam.txt; read with and without an image size (KITTI calib.txt has none).
#include "fuzz_common.h"
#include "monoscope/camera.h"
#include "monoscope/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string p = monoscope::fuzz::writeScratch(
      "calibration.yaml", std::string(reinterpret_cast<const char*>(data), size));
  try {
    (void)monoscope::calibrationFormat(p);
  } catch (const monoscope::Error&) {
  }
  for (const int w : {0, 640}) {
    try {
      monoscope::readCameraCalibration(p, w, w ? 480 : 0);
    } catch (const monoscope::Error&) {
    }
  }
  return 0;
}
