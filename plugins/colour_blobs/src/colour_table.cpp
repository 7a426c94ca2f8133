#include "colour_table.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rhr::plugins::colour_blobs {
namespace {

constexpr int kHueBins = 360 * 4;  // quarter degrees

int lowest_bit(std::uint32_t mask) {
  int i = 0;
  while ((mask & 1u) == 0) {
    mask >>= 1;
    ++i;
  }
  return i;
}

}  // namespace

ColourTable::ColourTable(std::vector<ColourClass> classes, int bits)
    : classes_(std::move(classes)), bits_(bits), shift_(8 - bits) {
  if (bits < kMinBits || bits > kMaxBits) {
    throw std::invalid_argument("lut_bits: " + std::to_string(bits) + " is outside " +
                                std::to_string(kMinBits) + ".." + std::to_string(kMaxBits));
  }
  if (classes_.empty() || classes_.size() > kMaxClasses) {
    throw std::invalid_argument("colour table: 1 to " + std::to_string(kMaxClasses) +
                                " classes, given " + std::to_string(classes_.size()));
  }

  // One mask per channel value: the classes whose prism admits it on that channel.
  std::vector<std::uint32_t> hue_mask(kHueBins, 0), sat_mask(256, 0), val_mask(256, 0);
  for (std::size_t k = 0; k < classes_.size(); ++k) {
    const ColourClass& c = classes_[k];
    const std::uint32_t bit = 1u << k;
    for (int h = 0; h < kHueBins; ++h) {
      // Membership of the bin's centre; the prism's saturation and value are open here.
      if (c.contains((h + 0.5) / 4.0, c.sat_lo, c.val_lo))
        hue_mask[static_cast<std::size_t>(h)] |= bit;
    }
    for (int s = c.sat_lo; s <= c.sat_hi; ++s) sat_mask[static_cast<std::size_t>(s)] |= bit;
    for (int v = c.val_lo; v <= c.val_hi; ++v) val_mask[static_cast<std::size_t>(v)] |= bit;
  }

  const std::size_t side = std::size_t{1} << bits_;
  table_.assign(side * side * side, 0);
  // The cell of top bits q holds the channel values q·2^shift ... (q+1)·2^shift − 1; its
  // centre stands for all of them.
  const double step = static_cast<double>(1 << shift_);
  std::vector<double> centre(side);
  for (std::size_t q = 0; q < side; ++q) centre[q] = static_cast<double>(q) * step + (step - 1) / 2;
  std::size_t i = 0;
  for (std::size_t qb = 0; qb < side; ++qb) {
    for (std::size_t qg = 0; qg < side; ++qg) {
      for (std::size_t qr = 0; qr < side; ++qr, ++i) {
        double h, s, v;
        bgr_to_hsv(centre[qb], centre[qg], centre[qr], h, s, v);
        const auto hb = std::min(kHueBins - 1, static_cast<int>(h * 4));
        const std::uint32_t mask = hue_mask[static_cast<std::size_t>(hb)] &
                                   sat_mask[static_cast<std::size_t>(std::lround(s))] &
                                   val_mask[static_cast<std::size_t>(std::lround(v))];
        if (mask) table_[i] = static_cast<std::uint8_t>(lowest_bit(mask) + 1);
      }
    }
  }
}

}  // namespace rhr::plugins::colour_blobs
