#include "output/false_colour.h"

// stb_easy_font is a header of static functions; not all of them are used.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#include <stb/stb_easy_font.h>
#pragma GCC diagnostic pop

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace penumbra::output {

FalseColourScale round_scale(double largest, const std::string& unit, double fixed_top) {
  FalseColourScale s;
  s.unit = unit;
  const double span = fixed_top > 0 ? fixed_top : (largest > 0 && std::isfinite(largest) ? largest : 1);
  // The largest round step that still gives at least 4 ticks above 0.
  const double decade = std::pow(10.0, std::floor(std::log10(span / 4)));
  double step = decade;
  for (double m : {10.0, 5.0, 2.5, 2.0, 1.0})
    if (span / (m * decade) >= 4 - 1e-9) {
      step = m * decade;
      break;
    }
  s.step = step;
  // A fixed top stays as given; otherwise the top is the first tick at or
  // above the largest value.
  s.top = fixed_top > 0 ? fixed_top : std::ceil(span / step - 1e-9) * step;
  return s;
}

std::array<unsigned char, 3> false_colour(const FalseColourScale& scale, double value) {
  double t = scale.top > 0 ? value / scale.top : 0;
  if (!(t >= 0)) t = 0;  // also NaN
  t = std::min(t, 1.0);
  // Turbo, polynomial fit of degree 5 (Copyright 2019 Google LLC, Apache-2.0);
  // the result is a display (sRGB-encoded) colour.
  static const double r[6] = {0.13572138, 4.61539260, -42.66032258, 132.13108234, -152.94239396,
                              59.28637943};
  static const double g[6] = {0.09140261, 2.19418839, 4.84296658, -14.18503333, 4.27729857,
                              2.82956604};
  static const double b[6] = {0.10667330, 12.64194608, -60.58204836, 110.36276771, -89.90310912,
                              27.34824973};
  auto poly = [t](const double* c) {
    double v = 0;
    for (int k = 5; k >= 0; --k) v = v * t + c[k];
    return (unsigned char)std::lround(255 * std::clamp(v, 0.0, 1.0));
  };
  return {poly(r), poly(g), poly(b)};
}

namespace {
void fill_rect(Image& img, int x0, int y0, int x1, int y1, const std::array<unsigned char, 3>& c) {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, img.width);
  y1 = std::min(y1, img.height);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      unsigned char* p = &img.rgb[(std::size_t(y) * img.width + x) * 3];
      p[0] = c[0];
      p[1] = c[1];
      p[2] = c[2];
    }
}
}  // namespace

void draw_text(Image& img, int x, int y, const std::string& text, int size,
               const std::array<unsigned char, 3>& colour) {
  // stb_easy_font writes 4 vertices of 16 bytes (x, y, z floats and an RGBA
  // colour) per quad, about 270 bytes per character.
  std::vector<char> buffer(300 * (text.size() + 1));
  std::string copy = text;
  const int quads = stb_easy_font_print(0, 0, copy.data(), nullptr, buffer.data(), int(buffer.size()));
  for (int q = 0; q < quads; ++q) {
    const float* v0 = reinterpret_cast<const float*>(buffer.data() + q * 64);
    const float* v2 = reinterpret_cast<const float*>(buffer.data() + q * 64 + 32);
    // The quads are axis-aligned on the font's integer grid.
    fill_rect(img, x + int(std::lround(v0[0] * size)), y + int(std::lround(v0[1] * size)),
              x + int(std::lround(v2[0] * size)), y + int(std::lround(v2[1] * size)), colour);
  }
}

int text_width(const std::string& text, int size) {
  std::string copy = text;
  return stb_easy_font_width(copy.data()) * size;
}

int text_height(int size) { return 7 * size; }  // capitals and digits: 7 font pixels

std::string tick_label(double value) {
  char buf[64];
  if (value == 0) return "0";
  const double a = std::abs(value);
  if (a >= 1e5 || a < 1e-3)
    std::snprintf(buf, sizeof buf, "%.3g", value);
  else
    std::snprintf(buf, sizeof buf, "%.6g", value);
  return buf;
}

Image with_legend(const Image& picture, const FalseColourScale& scale, const std::string& title) {
  const int size = 2;  // font pixel in image pixels
  const int bar_w = 24, gap = 8, margin = 12;
  const int n_ticks = int(std::floor(scale.top / scale.step + 1e-9));
  int label_w = text_width(scale.unit, size);
  for (int k = 0; k <= n_ticks; ++k)
    label_w = std::max(label_w, text_width(tick_label(k * scale.step), size));
  const int panel_w =
      margin + std::max(bar_w + gap + label_w, text_width(title, size)) + margin;
  Image out;
  out.height = std::max(picture.height, 200);
  out.width = picture.width + panel_w;
  out.rgb.assign(std::size_t(out.width) * out.height * 3, 255);
  const int py = (out.height - picture.height) / 2;
  for (int y = 0; y < picture.height; ++y)
    std::copy_n(&picture.rgb[std::size_t(y) * picture.width * 3], picture.width * 3,
                &out.rgb[(std::size_t(y + py) * out.width) * 3]);
  const std::array<unsigned char, 3> ink{0, 0, 0};
  const int x0 = picture.width + margin;
  int top = margin + text_height(size) / 2;
  if (!title.empty()) {
    draw_text(out, x0, margin, title, size, ink);
    top += text_height(size) + margin;
  }
  // The unit above the labels.
  draw_text(out, x0 + bar_w + gap, top - text_height(size) / 2, scale.unit, size, ink);
  top += text_height(size) + margin;
  const int bottom = out.height - margin - text_height(size) / 2;
  const int h = std::max(bottom - top, 1);
  for (int y = top; y < bottom; ++y) {
    const double v = scale.top * double(bottom - 1 - y) / std::max(h - 1, 1);
    fill_rect(out, x0, y, x0 + bar_w, y + 1, false_colour(scale, v));
  }
  for (int k = 0; k <= n_ticks; ++k) {
    const double v = k * scale.step;
    const int y = bottom - 1 - int(std::lround(v / scale.top * (h - 1)));
    fill_rect(out, x0 + bar_w, y, x0 + bar_w + gap / 2, y + 1, ink);
    draw_text(out, x0 + bar_w + gap, y - text_height(size) / 2, tick_label(v), size, ink);
  }
  return out;
}

}  // namespace penumbra::output
