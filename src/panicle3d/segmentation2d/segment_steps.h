#pragma once
// The steps of Segment (segment.h) worth checking on their own: which tiles go through
// the net and how its probabilities become the mask written. Internal to
// segmentation2d/ and its tests.
#include <vector>

#include <opencv2/core.hpp>

#include "panicle3d/segmentation2d/tiling.h"

namespace panicle3d::segmentation2d {

// The tiles of `layout` (row-major indices) holding a silhouette pixel of
// `padded_silhouette` (padded to the layout); every tile when it is empty.
std::vector<int> TilesToInfer(const TileLayout& layout, const cv::Mat& padded_silhouette);

// Probabilities are stored as 0..255: p > threshold <=> value > floor(255 threshold)
// (0.5 -> 127). Returns that floor.
double ProbabilityCut(double threshold);

// The mask written for a view: `probability` (CV_8UC1 at the decoded size) scaled to
// `full_size` (bilinear), above `cut`, and inside `silhouette` (full size) when given;
// 0/255.
cv::Mat PanicleMask(const cv::Mat& probability, const cv::Size& full_size, double cut, const cv::Mat& silhouette);

}  // namespace panicle3d::segmentation2d
