#include "armlab/host/cli/plot.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "armlab/common/error.hpp"

namespace armlab::host {

JointRecording read_recording(const std::string& csv_path) {
  std::ifstream in(csv_path);
  if (!in) throw Error(csv_path + ": cannot open the recording");
  JointRecording rec;
  std::string line;
  if (!std::getline(in, line)) throw Error(csv_path + ": empty file");
  std::stringstream header(line);
  std::string cell;
  std::getline(header, cell, ',');
  if (cell != "t") throw Error(csv_path + ":1: the header must start with 't', got '" + cell + "'");
  while (std::getline(header, cell, ',')) rec.joints.push_back(cell);
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    std::stringstream row(line);
    std::vector<double> values;
    while (std::getline(row, cell, ',')) {
      try {
        values.push_back(std::stod(cell));
      } catch (const std::exception&) {
        throw Error(csv_path + ":" + std::to_string(n) + ": '" + cell + "' is not a number");
      }
    }
    if (values.size() != rec.joints.size() + 1) {
      throw Error(csv_path + ":" + std::to_string(n) + ": " + std::to_string(values.size()) +
                  " values, expected " + std::to_string(rec.joints.size() + 1));
    }
    rec.time.push_back(values[0]);
    rec.position.emplace_back(values.begin() + 1, values.end());
  }
  return rec;
}

void plot_recording(const JointRecording& rec, const std::string& png_path, int width, int height) {
  if (rec.time.size() < 2) throw Error(png_path + ": fewer than two samples to plot");
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 70, right = 170, top = 40, bottom = 50;
  const cv::Rect area(left, top, width - left - right, height - top - bottom);
  double lo = 1e9, hi = -1e9;
  for (const auto& p : rec.position) {
    for (const double v : p) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  lo = std::floor(lo * 2) / 2;
  hi = std::ceil(hi * 2) / 2;
  if (hi - lo < 0.5) hi = lo + 0.5;
  const double t0 = rec.time.front(), t1 = std::max(rec.time.back(), t0 + 1e-6);
  const auto px = [&](double t, double v) {
    return cv::Point(area.x + static_cast<int>((t - t0) / (t1 - t0) * area.width),
                     area.y + area.height - static_cast<int>((v - lo) / (hi - lo) * area.height));
  };
  const cv::Scalar grid(225, 225, 225), ink(40, 40, 40);
  // Grid and labels: every 0.5 rad, and about ten time ticks.
  for (double v = lo; v <= hi + 1e-9; v += 0.5) {
    cv::line(img, px(t0, v), px(t1, v), grid, 1);
    std::ostringstream s;
    s.precision(1);
    s << std::fixed << v;
    cv::putText(img, s.str(), px(t0, v) + cv::Point(-55, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1,
                cv::LINE_AA);
  }
  const double step = std::max(0.5, std::round((t1 - t0) / 10.0 * 2) / 2);
  for (double t = t0; t <= t1 + 1e-9; t += step) {
    cv::line(img, px(t, lo), px(t, hi), grid, 1);
    std::ostringstream s;
    s.precision(1);
    s << std::fixed << t - t0;
    cv::putText(img, s.str(), px(t, lo) + cv::Point(-10, 20), cv::FONT_HERSHEY_SIMPLEX, 0.45, ink,
                1, cv::LINE_AA);
  }
  cv::rectangle(img, area, ink, 1);
  cv::putText(img, "time [s]", cv::Point(area.x + area.width / 2 - 30, height - 12),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, ink, 1, cv::LINE_AA);
  cv::putText(img, "joint angle [rad]", cv::Point(8, 25), cv::FONT_HERSHEY_SIMPLEX, 0.5, ink, 1,
              cv::LINE_AA);
  static const cv::Scalar kColours[] = {{200, 80, 30},  {40, 140, 40},  {30, 30, 210},
                                        {160, 40, 160}, {20, 160, 200}, {90, 90, 90}};
  for (std::size_t j = 0; j < rec.joints.size(); ++j) {
    const cv::Scalar c = kColours[j % 6];
    std::vector<cv::Point> pts;
    for (std::size_t i = 0; i < rec.time.size(); ++i)
      pts.push_back(px(rec.time[i], rec.position[i][j]));
    cv::polylines(img, pts, false, c, 2, cv::LINE_AA);
    const cv::Point key(area.x + area.width + 15, area.y + 20 + static_cast<int>(j) * 24);
    cv::line(img, key, key + cv::Point(25, 0), c, 3, cv::LINE_AA);
    cv::putText(img, rec.joints[j], key + cv::Point(32, 5), cv::FONT_HERSHEY_SIMPLEX, 0.5, ink, 1,
                cv::LINE_AA);
  }
  if (!cv::imwrite(png_path, img)) throw Error(png_path + ": cannot write the PNG");
}

}  // namespace armlab::host
