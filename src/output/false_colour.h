// False-colour pictures of a photometric quantity (lux, cd/m^2) and their
// legend: Google's Turbo colour map (A. Mikhailov, "Turbo, An Improved Rainbow
// Colormap for Visualization", 2019, in its published polynomial fit by
// R. Du), a linear scale from 0 to a round maximum, and a scale bar with its
// values, the text drawn with stb_easy_font's quads.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "output/image.h"

namespace penumbra::output {

// A linear scale from 0 to `top` with labelled ticks every `step`; `top` is a
// whole number of steps, and step is 1, 2, 2.5 or 5 times a power of ten.
struct FalseColourScale {
  double top = 1, step = 0.2;
  std::string unit;  // "lux", "cd/m2"
};

// The round scale over [0, largest] (largest > 0; 0 or less gives [0, 1])
// with 4 to 10 ticks; `fixed_top` > 0 sets the top instead (ticks follow).
FalseColourScale round_scale(double largest, const std::string& unit, double fixed_top = 0);

// The display colour (8-bit sRGB) of `value` on the scale: Turbo at
// value / top, clamped to [0, 1] (values above the top show its colour).
std::array<unsigned char, 3> false_colour(const FalseColourScale& scale, double value);

// Draws `text` (ASCII) with its top-left corner at (x, y), each font pixel
// `size` × `size` image pixels, clipped to the image.
void draw_text(Image& image, int x, int y, const std::string& text, int size,
               const std::array<unsigned char, 3>& colour);
// Width and height in image pixels of `text` at `size`.
int text_width(const std::string& text, int size);
int text_height(int size);

// The tick label of a value ("0", "250", "2.5", "1.2e+04").
std::string tick_label(double value);

// `picture` with a legend panel on its right: the colour bar of `scale` from
// 0 (bottom) to its top, its tick values and unit; the panel is as tall as
// the picture (at least 200 pixels; the picture is centred vertically if it
// is shorter). `title` (may be empty) goes above the bar.
Image with_legend(const Image& picture, const FalseColourScale& scale, const std::string& title);

}  // namespace penumbra::output
