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
// row labels (no margin for either when there are none).
cv::Mat contactSheet(const std::vector<std::vector<cv::Mat>> &rows,
                     const std::vector<std::string> &columnTitles,
                     const std::vector<std::string> &rowLabels, cv::Size cell);

// A contactSheet() filled one frame at a time, `columns` across, each frame scaled to
// `tileWidth` pixels wide (keeping its aspect; the cells take the tallest).
class ContactSheet {
  public:
    ContactSheet(int columns, int tileWidth) : columns_(columns), tileWidth_(tileWidth) {}
    void add(const cv::Mat &image);
    bool empty() const { return tiles_.empty(); }
    cv::Mat render() const;  // one image; white where the last row is short; empty if no frames

  private:
    int columns_;
    int tileWidth_;
    std::vector<cv::Mat> tiles_;
};

// Stacks images vertically (widths padded to the widest).
cv::Mat stackVertical(const std::vector<cv::Mat> &images);

std::vector<cv::Scalar> palette();

}  // namespace ftd::tools
