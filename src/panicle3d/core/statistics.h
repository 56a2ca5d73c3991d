#pragma once
// Small order statistics shared by the stages (calibration's outlier threshold, the view
// check's robust z-scores).
#include <vector>

namespace panicle3d {

// The median (the mean of the middle two for an even count); InternalError when empty.
double Median(std::vector<double> values);

}  // namespace panicle3d
