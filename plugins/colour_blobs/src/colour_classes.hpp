#pragma once
// Colour classes: HSV prisms read from a colour file (config/colours.yaml), the seed's
// description of what each colour-coded object looks like (§2.1.1.1).

#include <array>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace rhr::plugins::colour_blobs {

/// A colour file or a class selection that cannot be used; the message names the file,
/// line and column (or the parameter) and why.
class ColourError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// One colour class: a prism in HSV. Hue in degrees, half-open [lo, lo + width) read
/// around the circle, so a red written [340, 20] or [-20, 20] is one range through 0.
/// Saturation and value are the 8-bit scales (S = 255·(max − min)/max, V = max), closed.
struct ColourClass {
  std::string name;
  double hue_lo_deg = 0;       ///< in [0, 360)
  double hue_width_deg = 360;  ///< in (0, 360]; 360: every hue
  int sat_lo = 0, sat_hi = 255;
  int val_lo = 0, val_hi = 255;
  std::array<std::uint8_t, 3> display_bgr{255, 255, 255};  ///< overlay colour

  /// True when the HSV triple (hue in degrees, s and v on 0..255) lies in the prism.
  bool contains(double hue_deg, double sat, double val) const;
};

/// At most this many classes are told apart (one bit each in the table's class masks).
inline constexpr std::size_t kMaxClasses = 32;

/// Reads a colour file: `rhr_colours: 1` and `classes:`, a list of
/// `{ name, hue: [lo, hi] | any, saturation: [lo, hi], value: [lo, hi], display: [r, g, b] }`.
/// Unknown keys, repeated or malformed names, inverted or empty ranges, more than
/// kMaxClasses classes: ColourError naming file:line:col and the field.
std::vector<ColourClass> read_colour_file(const std::filesystem::path& path);
/// The same, from text; `source` names it in errors.
std::vector<ColourClass> parse_colour_text(const std::string& text, const std::string& source);

/// The classes of `all` named in `names`, in the order given; empty names: all of them.
/// A name the file lacks: ColourError naming `field` and listing the file's classes.
std::vector<ColourClass> select_classes(const std::vector<ColourClass>& all,
                                        const std::vector<std::string>& names,
                                        const std::string& field);

/// Hue (degrees, [0, 360)), saturation and value (0..255) of a BGR colour, the same
/// formulas as OpenCV's BGR→HSV on 8-bit images, without the rounding.
void bgr_to_hsv(double b, double g, double r, double& hue_deg, double& sat, double& val);

}  // namespace rhr::plugins::colour_blobs
