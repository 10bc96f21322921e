// A small SVG line chart for the bench's scaling figures (issue #9 asks for a plot in the README):
// series of (x, y) points, linear axes from 0 with "nice" ticks, markers, a legend. No library:
// the picture is a few dozen SVG elements.
#pragma once

#include "actiond/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace actiond::bench {

struct PlotSeries {
  std::string name;
  std::vector<std::pair<double, double>> points;  // (x, y), drawn in this order
};

struct PlotOptions {
  std::string title, x_label, y_label;
  int width = 720, height = 420;
};

// The step of about `n` ticks over [0, top]: 1, 2 or 5 times a power of ten.
inline double nice_step(double top, int n) {
  const double raw = top / std::max(1, n);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

inline std::string svg_number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return b;
}

inline void write_svg_plot(const std::string& path, const std::vector<PlotSeries>& series, const PlotOptions& o) {
  double xmax = 0, ymax = 0;
  for (const auto& s : series)
    for (auto [x, y] : s.points) xmax = std::max(xmax, x), ymax = std::max(ymax, y);
  if (xmax <= 0) xmax = 1;
  if (ymax <= 0) ymax = 1;
  const double xs = nice_step(xmax, 6), ys = nice_step(ymax, 6);
  xmax = std::ceil(xmax / xs) * xs, ymax = std::ceil(ymax / ys) * ys;
  const double left = 64, right = 170, top = 40, bottom = 52;  // margins; the legend sits right
  const double pw = o.width - left - right, ph = o.height - top - bottom;
  auto px = [&](double x) { return left + pw * x / xmax; };
  auto py = [&](double y) { return top + ph * (1 - y / ymax); };
  static const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#111111", "#9467bd", "#8c564b"};

  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << o.width << "\" height=\"" << o.height
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg << "<text x=\"" << o.width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">" << o.title << "</text>\n";
  for (double y = 0; y <= ymax + 1e-9; y += ys)
    svg << "<line x1=\"" << left << "\" x2=\"" << left + pw << "\" y1=\"" << py(y) << "\" y2=\"" << py(y)
        << "\" stroke=\"#ddd\"/><text x=\"" << left - 6 << "\" y=\"" << py(y) + 4 << "\" text-anchor=\"end\">"
        << svg_number(y) << "</text>\n";
  for (double x = 0; x <= xmax + 1e-9; x += xs)
    svg << "<line x1=\"" << px(x) << "\" x2=\"" << px(x) << "\" y1=\"" << top << "\" y2=\"" << top + ph
        << "\" stroke=\"#eee\"/><text x=\"" << px(x) << "\" y=\"" << top + ph + 16 << "\" text-anchor=\"middle\">"
        << svg_number(x) << "</text>\n";
  svg << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
      << "\" fill=\"none\" stroke=\"#333\"/>\n";
  svg << "<text x=\"" << left + pw / 2 << "\" y=\"" << o.height - 12 << "\" text-anchor=\"middle\">" << o.x_label
      << "</text>\n<text transform=\"translate(16," << top + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
      << o.y_label << "</text>\n";
  for (size_t i = 0; i < series.size(); ++i) {
    const char* c = colours[i % (sizeof colours / sizeof *colours)];
    std::ostringstream pts;
    for (auto [x, y] : series[i].points) pts << px(x) << "," << py(y) << " ";
    svg << "<polyline fill=\"none\" stroke=\"" << c << "\" stroke-width=\"2\" points=\"" << pts.str() << "\"/>\n";
    for (auto [x, y] : series[i].points)
      svg << "<circle cx=\"" << px(x) << "\" cy=\"" << py(y) << "\" r=\"3\" fill=\"" << c << "\"/>\n";
    const double ly = top + 12 + 20 * double(i);
    svg << "<line x1=\"" << left + pw + 14 << "\" x2=\"" << left + pw + 38 << "\" y1=\"" << ly << "\" y2=\"" << ly
        << "\" stroke=\"" << c << "\" stroke-width=\"2\"/><text x=\"" << left + pw + 44 << "\" y=\"" << ly + 4
        << "\">" << series[i].name << "</text>\n";
  }
  svg << "</svg>\n";
  std::ofstream f(path);
  if (!(f << svg.str())) throw InputError("cannot write " + path);
}

}  // namespace actiond::bench
