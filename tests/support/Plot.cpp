#include "Plot.h"

#include <glm/geometric.hpp>
#include <stb_easy_font.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace fv {

namespace {

struct Canvas {
  Image img;
  void fill(int x0, int y0, int x1, int y1, glm::vec3 c) {
    x0 = std::max(x0, 0), y0 = std::max(y0, 0), x1 = std::min(x1, img.width), y1 = std::min(y1, img.height);
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) img.at(x, y) = glm::vec4(c, 1.0f);
  }
  void dot(double x, double y, double r, glm::vec3 c) {
    for (int yy = int(std::floor(y - r)); yy <= int(std::ceil(y + r)); ++yy)
      for (int xx = int(std::floor(x - r)); xx <= int(std::ceil(x + r)); ++xx)
        if ((xx + 0.5 - x) * (xx + 0.5 - x) + (yy + 0.5 - y) * (yy + 0.5 - y) <= r * r && xx >= 0 && yy >= 0 &&
            xx < img.width && yy < img.height)
          img.at(xx, yy) = glm::vec4(c, 1.0f);
  }
  void line(glm::dvec2 a, glm::dvec2 b, double width, glm::vec3 c) {
    const double len = glm::length(b - a);
    const int steps = std::max(1, int(len * 2));
    for (int i = 0; i <= steps; ++i) dot(a.x + (b.x - a.x) * i / steps, a.y + (b.y - a.y) * i / steps, width * 0.5, c);
  }
  // stb_easy_font quads, scaled; `vertical` turns the text 90 degrees counter-clockwise.
  void text(double x, double y, const std::string& s, double scale, glm::vec3 c, bool vertical = false) {
    static char buffer[60000];
    std::string copy = s;
    unsigned char col[4] = {0, 0, 0, 255};
    const int quads = stb_easy_font_print(0, 0, copy.data(), col, buffer, sizeof buffer);
    for (int q = 0; q < quads; ++q) {
      const float* v0 = reinterpret_cast<const float*>(buffer + q * 64);
      const float* v2 = reinterpret_cast<const float*>(buffer + q * 64 + 32);
      const double ax = v0[0] * scale, ay = v0[1] * scale, bx = v2[0] * scale, by = v2[1] * scale;
      if (!vertical) fill(int(std::lround(x + ax)), int(std::lround(y + ay)), int(std::lround(x + bx)), int(std::lround(y + by)), c);
      else fill(int(std::lround(x + ay)), int(std::lround(y - bx)), int(std::lround(x + by)), int(std::lround(y - ax)), c);
    }
  }
  static double textWidth(const std::string& s, double scale) {
    std::string copy = s;
    return stb_easy_font_width(copy.data()) * scale;
  }
};

// Tick values for a linear axis: 1, 2 or 5 times a power of ten, about n of them.
std::vector<double> linearTicks(double lo, double hi, int n) {
  const double raw = (hi - lo) / std::max(1, n);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double step = raw / p < 1.5 ? p : raw / p < 3.5 ? 2 * p : raw / p < 7.5 ? 5 * p : 10 * p;
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) t.push_back(std::fabs(v) < step * 1e-9 ? 0.0 : v);
  return t;
}

// Short labels: 20K, 5M rather than 2e+04, so that log-axis ticks do not run together.
std::string label(double v) {
  char b[32];
  const double a = std::fabs(v);
  if (a >= 1e9) std::snprintf(b, sizeof b, "%gG", v / 1e9);
  else if (a >= 1e6) std::snprintf(b, sizeof b, "%gM", v / 1e6);
  else if (a >= 1e4) std::snprintf(b, sizeof b, "%gK", v / 1e3);
  else if (a < 1e-2 && v != 0.0) std::snprintf(b, sizeof b, "%.0e", v);
  else std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace

Image renderPlot(const PlotOptions& o, const std::vector<PlotSeries>& series) {
  Canvas cv{Image(o.width, o.height, glm::vec4(1.0f))};
  const int left = 80, right = 200, top = 50, bottom = 60;
  const int px0 = left, px1 = o.width - right, py0 = top, py1 = o.height - bottom;

  double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
  for (const PlotSeries& s : series)
    for (const glm::dvec2& p : s.points) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || (o.logX && p.x <= 0)) continue;
      xlo = std::min(xlo, p.x), xhi = std::max(xhi, p.x), ylo = std::min(ylo, p.y), yhi = std::max(yhi, p.y);
    }
  if (!(xlo <= xhi)) xlo = 1, xhi = 10, ylo = 0, yhi = 1;
  auto fx = [&](double x) { return o.logX ? std::log10(x) : x; };
  double ax0 = fx(xlo), ax1 = fx(xhi);
  if (o.logX) ax0 = std::floor(ax0 * 2) / 2, ax1 = std::ceil(ax1 * 2) / 2;
  if (ax1 - ax0 < 1e-9) ax0 -= 0.5, ax1 += 0.5;
  if (!o.logX) {
    const double pad = 0.05 * (ax1 - ax0);
    ax0 -= pad, ax1 += pad;
  }
  double ay0 = ylo, ay1 = yhi;
  if (ay1 - ay0 < 1e-9) ay0 -= 1, ay1 += 1;
  const double ypad = 0.08 * (ay1 - ay0);
  ay0 -= ypad, ay1 += ypad;
  auto toPx = [&](glm::dvec2 p) {
    return glm::dvec2(px0 + (fx(p.x) - ax0) / (ax1 - ax0) * (px1 - px0), py1 - (p.y - ay0) / (ay1 - ay0) * (py1 - py0));
  };

  const glm::vec3 grid(0.88f), ink(0.1f);
  // Grid and ticks.
  std::vector<double> xt;
  if (o.logX) {
    for (double e = std::floor(ax0); e <= ax1 + 1e-9; e += 1)
      for (double m : {1.0, 2.0, 5.0})
        if (double v = m * std::pow(10.0, e); fx(v) >= ax0 - 1e-9 && fx(v) <= ax1 + 1e-9) xt.push_back(v);
  } else {
    xt = linearTicks(ax0, ax1, 6);
  }
  double lastRight = -INFINITY;
  for (double v : xt) {
    const double x = toPx({v, ay0}).x;
    cv.fill(int(x), py0, int(x) + 1, py1, grid);
    const std::string s = label(v);
    const double w = Canvas::textWidth(s, 1.5);
    if (x - w / 2 < lastRight + 8) continue;  // would touch the previous label: grid line only
    cv.text(x - w / 2, py1 + 8, s, 1.5, ink);
    lastRight = x + w / 2;
  }
  for (double v : linearTicks(ay0, ay1, 6)) {
    const double y = toPx({xlo, v}).y;
    cv.fill(px0, int(y), px1, int(y) + 1, grid);
    const std::string s = label(v);
    cv.text(px0 - 8 - Canvas::textWidth(s, 1.5), y - 5, s, 1.5, ink);
  }
  cv.fill(px0, py0, px0 + 2, py1, ink);
  cv.fill(px0, py1 - 1, px1, py1 + 1, ink);
  cv.text(px0, 16, o.title, 2.0, ink);
  cv.text((px0 + px1) / 2.0 - Canvas::textWidth(o.xLabel, 1.5) / 2, o.height - 26, o.xLabel, 1.5, ink);
  cv.text(14, (py0 + py1) / 2.0 + Canvas::textWidth(o.yLabel, 1.5) / 2, o.yLabel, 1.5, ink, true);

  // Series, then the legend.
  int legendY = py0 + 4;
  for (const PlotSeries& s : series) {
    std::vector<glm::dvec2> pts;
    for (const glm::dvec2& p : s.points)
      if (std::isfinite(p.x) && std::isfinite(p.y) && !(o.logX && p.x <= 0)) pts.push_back(toPx(p));
    if (s.connect)
      for (std::size_t i = 1; i < pts.size(); ++i) cv.line(pts[i - 1], pts[i], 2.0, s.color);
    for (const glm::dvec2& p : pts) cv.dot(p.x, p.y, 4.5, s.color);
    cv.dot(px1 + 20, legendY + 5, 4.5, s.color);
    cv.text(px1 + 32, legendY, s.name, 1.5, ink);
    legendY += 22;
  }
  return cv.img;
}

}  // namespace fv
