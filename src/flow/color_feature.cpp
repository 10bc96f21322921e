#include "actiond/flow/color_feature.hpp"

#include "actiond/core/error.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::flow {

ColorSpace parse_color_space(const std::string& name) {
  if (name == "rgb") return ColorSpace::Rgb;
  if (name == "hsv") return ColorSpace::Hsv;
  throw InputError("flow.match.color_space: expected \"rgb\" or \"hsv\", got \"" + name + "\"");
}

void color_feature(uint8_t r, uint8_t g, uint8_t b, ColorSpace space, float out[3]) {
  constexpr float k = 1.f / 255.f;
  const float fr = r * k, fg = g * k, fb = b * k;
  if (space == ColorSpace::Rgb) {
    out[0] = fr, out[1] = fg, out[2] = fb;
    return;
  }
  // Hexagonal hue (the usual RGB->HSV conversion), then the cone point of radius chroma = s v.
  const float mx = std::max({fr, fg, fb}), mn = std::min({fr, fg, fb});
  const float chroma = mx - mn;
  float h = 0;  // in sextants, [0, 6)
  if (chroma > 0) {
    if (mx == fr)
      h = std::fmod((fg - fb) / chroma + 6.f, 6.f);
    else if (mx == fg)
      h = (fb - fr) / chroma + 2.f;
    else
      h = (fr - fg) / chroma + 4.f;
  }
  const float angle = h * float(M_PI / 3.0);
  out[0] = chroma * std::cos(angle);
  out[1] = chroma * std::sin(angle);
  out[2] = mx;
}

}  // namespace actiond::flow
