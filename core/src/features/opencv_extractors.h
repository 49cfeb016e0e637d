// OpenCV's SIFT, ORB and AKAZE behind FeatureExtractor (internal).
#pragma once

#include <memory>
#include <string>

#include "monoscope/features.h"

namespace monoscope::detail {

// name: "sift", "orb" or "akaze"; cap: keep the N strongest (0 = all; ORB: 0 means 1000).
std::unique_ptr<FeatureExtractor> makeOpenCvExtractor(const std::string& name, int cap);

// Strongest first (response descending, then y, x, size), descriptor rows permuted alike,
// then at most `cap` kept (0 = all).
void sortStrongestFirst(std::vector<cv::KeyPoint>* kps, cv::Mat* desc, int cap);

}  // namespace monoscope::detail
