#pragma once
// BGR → colour class by one look-up per pixel (seed §2.1.1.1: "a look-up table of variable
// resolution"; 7 bits per channel there).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "colour_classes.hpp"

namespace rhr::plugins::colour_blobs {

/// The table: the top `bits` of each of B, G and R index one byte, the class number
/// (1-based index into classes(); 0: no class). Built CMVision's way (Bruce et al. 2000):
/// each cell's centre colour is turned into HSV, and three one-dimensional tables (hue in
/// quarter degrees, saturation, value) give each a mask of the classes whose prism admits
/// it; the masks are ANDed, and where prisms overlap the class listed first wins.
class ColourTable {
 public:
  static constexpr int kMinBits = 5;
  static constexpr int kMaxBits = 8;

  /// `bits` in [kMinBits, kMaxBits]; 1 to kMaxClasses classes. Else std::invalid_argument.
  ColourTable(std::vector<ColourClass> classes, int bits);

  int bits() const { return bits_; }
  const std::vector<ColourClass>& classes() const { return classes_; }
  /// Bytes held by the table.
  std::size_t memory_bytes() const { return table_.size(); }

  /// The class number of one BGR pixel.
  std::uint8_t classify(std::uint8_t b, std::uint8_t g, std::uint8_t r) const {
    return table_[index(b, g, r)];
  }
  std::size_t index(std::uint8_t b, std::uint8_t g, std::uint8_t r) const {
    return (static_cast<std::size_t>(b >> shift_) << (2 * bits_)) |
           (static_cast<std::size_t>(g >> shift_) << bits_) | static_cast<std::size_t>(r >> shift_);
  }
  const std::uint8_t* data() const { return table_.data(); }
  int shift() const { return shift_; }

 private:
  std::vector<ColourClass> classes_;
  int bits_ = 7;
  int shift_ = 1;
  std::vector<std::uint8_t> table_;
};

}  // namespace rhr::plugins::colour_blobs
