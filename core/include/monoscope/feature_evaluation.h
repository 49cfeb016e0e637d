// Monoscope: evaluation of feature extractors on image pairs related by a homography:
// repeatability and matching score in the protocol of Mikolajczyk et al. ("A comparison of
// affine region detectors", IJCV 65, 2005; "A performance evaluation of local descriptors",
// PAMI 27, 2005).
//
//   FeatureSet f1 = ex->extract(img1), f2 = ex->extract(img2);
//   HomographyEvaluation e = evaluateHomographyPair(f1, f2, readHomography("graf/H1to2p"));
//   e.repeatability; e.matchingScore;
//
// docs/features.md ("Repeatability and matching score") states the protocol (common part,
// overlap error, thresholds) and the figures; `monoscope-cli features-eval` prints them.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "monoscope/features.h"

namespace monoscope {

struct HomographyEvalOptions {
  double maxOverlapError = 0.4;
  double normalisedRadius_px = 30.0;
  double maxMatchDistance_px = 3.0;
  // Grid points across the smaller side of the regions' bounding box when integrating the
  // overlap (cv::evaluateFeatureDetector uses 50).
  int overlapGridSteps = 50;
};

struct HomographyEvaluation {
  int keypoints1 = 0, keypoints2 = 0;  // all keypoints of each image
  int common1 = 0, common2 = 0;        // those in the common part
  int correspondences = 0;             // one-to-one, overlap error below the limit
  double repeatability = 0.0;          // correspondences / min(common1, common2); 0 if none
  int correctMatches = 0;              // NN descriptor matches within the distance
  double matchingScore = 0.0;          // correctMatches / min(common1, common2); 0 if none
};

// Evaluates two images' features (their imageSize must be set) with H mapping image-1
// pixels to image 2. Matching needs descriptors of one type in both sets; without
// descriptors the matching score is 0. Throws Error for a singular H or mismatched
// descriptors.
HomographyEvaluation evaluateHomographyPair(const FeatureSet& f1, const FeatureSet& f2,
                                            const cv::Matx33d& H12,
                                            const HomographyEvalOptions& o = {});

// Overlap error of two elliptic regions x'·M·x <= 1 about their centres (M symmetric,
// positive definite), after the normalisation above: both scaled about their own centres by
// normalisedRadius / sqrt(semi-axes product of region 1), the offset of the centres unscaled.
// 1 when they do not overlap.
double regionOverlapError(cv::Point2d c1, const cv::Matx22d& M1, cv::Point2d c2,
                          const cv::Matx22d& M2, const HomographyEvalOptions& o = {});

// A 3x3 homography: the Oxford text format (nine numbers, row by row) or, for .xml/.yml/
// .yaml/.json files, the first 3x3 matrix of an OpenCV FileStorage (e.g. opencv-doc's
// H1to3p.xml). Throws Error naming the file (and the line, for text) when it cannot.
cv::Matx33d readHomography(const std::string& path);

}  // namespace monoscope
