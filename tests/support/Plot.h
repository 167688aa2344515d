#pragma once
// Small scatter/line charts rendered on the CPU into an Image (written as PNG by
// fv-bench): axes with ticks, a grid, one colour per series, a legend. Text with
// stb_easy_font. Enough for speed-against-error plots, nothing more.

#include <fv/image/Image.h>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <string>
#include <vector>

namespace fv {

struct PlotSeries {
  std::string name;
  glm::vec3 color{0.0f};
  std::vector<glm::dvec2> points;  // drawn in this order
  bool connect = true;             // a line through the points, besides the markers
};

struct PlotOptions {
  std::string title, xLabel, yLabel;
  bool logX = false;
  int width = 900, height = 600;
};

Image renderPlot(const PlotOptions& options, const std::vector<PlotSeries>& series);

}  // namespace fv
