#pragma once
// The colour half of the 6-D match point (thesis 5.3.1): RGB, or HSV embedded as a cone.
#include <cstdint>
#include <string>

namespace actiond::flow {

enum class ColorSpace { Rgb, Hsv };

// "rgb" or "hsv"; anything else is an InputError naming the value.
ColorSpace parse_color_space(const std::string& name);

// Three coordinates in [0, 1] (RGB) or [-1, 1] (HSV cone: s v cos h, s v sin h, v). The cone,
// unlike a plain (h, s, v), has no seam at red and shrinks hue to nothing where a pixel is grey
// or dark, where a camera's hue is noise.
void color_feature(uint8_t r, uint8_t g, uint8_t b, ColorSpace space, float out[3]);

}  // namespace actiond::flow
