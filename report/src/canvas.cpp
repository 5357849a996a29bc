#include "cbtrl/report/canvas.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>

namespace cbtrl::report {

const std::array<std::array<std::uint8_t, 7>, 64>& fontGlyphs();

Color paletteColor(int index) {
  static constexpr Color kPalette[] = {{0, 114, 178}, {213, 94, 0},   {0, 158, 115}, {204, 121, 167},
                                       {230, 159, 0}, {86, 180, 233}, {0, 0, 0},     {240, 228, 66}};
  return kPalette[((index % 8) + 8) % 8];
}

Color divergingColor(double v) {
  v = std::clamp(v, -1.0, 1.0);
  const auto mix = [](double a, double b, double t) { return static_cast<std::uint8_t>(std::lround(a + (b - a) * t)); };
  if (v < 0) return {mix(255, 202, -v), mix(255, 0, -v), mix(255, 32, -v)};
  return {mix(255, 5, v), mix(255, 113, v), mix(255, 176, v)};
}

Canvas::Canvas(int width, int height, Color background) : width_(width), height_(height) {
  rgb_.resize(static_cast<std::size_t>(width) * height * 3);
  for (std::size_t i = 0; i < rgb_.size(); i += 3) {
    rgb_[i] = background.r, rgb_[i + 1] = background.g, rgb_[i + 2] = background.b;
  }
}

void Canvas::pixel(int x, int y, Color c) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
  const std::size_t i = (static_cast<std::size_t>(y) * width_ + x) * 3;
  rgb_[i] = c.r, rgb_[i + 1] = c.g, rgb_[i + 2] = c.b;
}

void Canvas::fillRect(int x0, int y0, int x1, int y1, Color c) {
  if (x0 > x1) std::swap(x0, x1);
  if (y0 > y1) std::swap(y0, y1);
  for (int y = std::max(0, y0); y <= std::min(height_ - 1, y1); ++y) {
    for (int x = std::max(0, x0); x <= std::min(width_ - 1, x1); ++x) pixel(x, y, c);
  }
}

void Canvas::rect(int x0, int y0, int x1, int y1, Color c) {
  line(x0, y0, x1, y0, c);
  line(x1, y0, x1, y1, c);
  line(x1, y1, x0, y1, c);
  line(x0, y1, x0, y0, c);
}

void Canvas::line(double x0, double y0, double x1, double y1, Color c, int thickness) {
  const double len = std::max(std::abs(x1 - x0), std::abs(y1 - y0));
  const int steps = std::max(1, static_cast<int>(std::ceil(len)));
  const int r = thickness / 2;
  for (int i = 0; i <= steps; ++i) {
    const double t = static_cast<double>(i) / steps;
    const int x = static_cast<int>(std::lround(x0 + (x1 - x0) * t));
    const int y = static_cast<int>(std::lround(y0 + (y1 - y0) * t));
    for (int dy = -r; dy <= thickness - 1 - r; ++dy) {
      for (int dx = -r; dx <= thickness - 1 - r; ++dx) pixel(x + dx, y + dy, c);
    }
  }
}

void Canvas::fillCircle(double cx, double cy, double radius, Color c) {
  for (int y = static_cast<int>(cy - radius); y <= static_cast<int>(cy + radius) + 1; ++y) {
    for (int x = static_cast<int>(cx - radius); x <= static_cast<int>(cx + radius) + 1; ++x) {
      if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= radius * radius) pixel(x, y, c);
    }
  }
}

void Canvas::circle(double cx, double cy, double radius, Color c) {
  const int n = std::max(16, static_cast<int>(radius * 8));
  for (int i = 0; i < n; ++i) {
    const double a0 = 2 * M_PI * i / n, a1 = 2 * M_PI * (i + 1) / n;
    line(cx + radius * std::cos(a0), cy + radius * std::sin(a0), cx + radius * std::cos(a1), cy + radius * std::sin(a1), c);
  }
}

namespace {
// Calls put(k, row, col) for every set pixel of the 5x7 glyphs of s.
template <class Put>
void forEachGlyphPixel(const std::string& s, Put put) {
  const auto& glyphs = fontGlyphs();
  for (std::size_t k = 0; k < s.size(); ++k) {
    int ch = std::toupper(static_cast<unsigned char>(s[k]));
    if (ch < 32 || ch > 95) ch = '?';
    const auto& g = glyphs[ch - 32];
    for (int row = 0; row < 7; ++row) {
      for (int col = 0; col < 5; ++col) {
        if ((g[row] >> (4 - col)) & 1U) put(static_cast<int>(k), row, col);
      }
    }
  }
}
}  // namespace

void Canvas::text(int x, int y, const std::string& s, Color c, int scale) {
  forEachGlyphPixel(s, [&](int k, int row, int col) {
    const int px = x + (k * 6 + col) * scale, py = y + row * scale;
    fillRect(px, py, px + scale - 1, py + scale - 1, c);
  });
}

void Canvas::textVertical(int x, int y, const std::string& s, Color c, int scale) {
  // Reads bottom to top: each glyph rotated 90 degrees counter-clockwise.
  forEachGlyphPixel(s, [&](int k, int row, int col) {
    const int px = x + row * scale, py = y - (k * 6 + col) * scale;
    fillRect(px, py, px + scale - 1, py + scale - 1, c);
  });
}

}  // namespace cbtrl::report
