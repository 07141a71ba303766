#pragma once
// Small raster charts and contact sheets drawn with OpenCV, for the reports the tools write
// (people would rather look at a picture than read a table). Not thread-safe.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace ftd::tools {

struct Series {
    std::string label;
    std::vector<double> y;  // x = 1..n
    cv::Scalar colour;
};

// A line chart with axes, ticks, a title and a legend.
cv::Mat lineChart(const std::string &title, const std::string &xLabel, const std::string &yLabel,
                  const std::vector<Series> &series, cv::Size size = {640, 360},
                  bool yFromZero = true);

// Images in a grid (rows x columns, each cell resized to `cell`), with column headings and
// row labels.
cv::Mat contactSheet(const std::vector<std::vector<cv::Mat>> &rows,
                     const std::vector<std::string> &columnTitles,
                     const std::vector<std::string> &rowLabels, cv::Size cell);

// Stacks images vertically (widths padded to the widest).
cv::Mat stackVertical(const std::vector<cv::Mat> &images);

std::vector<cv::Scalar> palette();

}  // namespace ftd::tools
