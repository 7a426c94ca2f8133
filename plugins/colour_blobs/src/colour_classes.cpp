#include "colour_classes.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <tuple>

namespace rhr::plugins::colour_blobs {
namespace {

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& field,
                         const std::string& why) const {
    std::ostringstream os;
    os << source_;
    const YAML::Mark m = at.Mark();
    if (m.line >= 0) os << ':' << m.line + 1 << ':' << m.column + 1;
    os << ": " << field << ": " << why;
    throw ColourError(os.str());
  }

  void only_keys(const YAML::Node& map, const std::string& field,
                 const std::set<std::string>& allowed) const {
    if (!map.IsMap()) fail(map, field, "expected a mapping");
    for (const auto& kv : map) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
      if (allowed.count(key) == 0) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(kv.first, field, "unknown key '" + key + "' (expected one of: " + list + ")");
      }
    }
  }

  double number(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail(n, field, "expected a number");
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, field, "'" + n.Scalar() + "' is not a number");
    }
    if (!std::isfinite(v)) fail(n, field, "must be finite");
    return v;
  }

  // A closed [lo, hi] range; `what` says what the two numbers are.
  std::pair<double, double> range(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence()) fail(n, field, "expected [lo, hi]");
    if (n.size() != 2) {
      fail(n, field,
           n.size() == 0 ? "empty range: expected [lo, hi]"
                         : "expected [lo, hi], found " + std::to_string(n.size()) + " numbers");
    }
    return {number(n[0], field + "[0]"), number(n[1], field + "[1]")};
  }

  // Saturation or value: integers 0..255, lo <= hi.
  std::pair<int, int> channel(const YAML::Node& n, const std::string& field) const {
    const auto [lo, hi] = range(n, field);
    for (double v : {lo, hi}) {
      if (v < 0 || v > 255 || v != std::floor(v)) {
        fail(n, field, "bounds are whole numbers in 0..255");
      }
    }
    if (lo > hi) {
      fail(n, field,
           "inverted range [" + std::to_string(static_cast<int>(lo)) + ", " +
               std::to_string(static_cast<int>(hi)) + "]: lo must not exceed hi");
    }
    return {static_cast<int>(lo), static_cast<int>(hi)};
  }

  void hue(const YAML::Node& n, const std::string& field, ColourClass& c) const {
    if (n.IsScalar() && n.Scalar() == "any") {
      c.hue_lo_deg = 0;
      c.hue_width_deg = 360;
      return;
    }
    const auto [lo, hi] = range(n, field);
    if (lo < -360 || lo > 360 || hi < -360 || hi > 360) {
      fail(n, field, "hue bounds are degrees in -360..360");
    }
    double width = hi - lo;
    if (width < 0) width += 360;  // written through 0, e.g. [340, 20]
    if (width == 0) fail(n, field, "empty hue range (lo equals hi); write `any` for every hue");
    if (width > 360) fail(n, field, "a hue range spans at most 360 degrees");
    c.hue_lo_deg = std::fmod(lo + 360.0, 360.0);
    c.hue_width_deg = width;
  }

  std::vector<ColourClass> classes(const YAML::Node& root) const {
    if (!root.IsMap()) fail(root, "(file)", "expected a mapping with rhr_colours and classes");
    only_keys(root, "(file)", {"rhr_colours", "classes"});
    if (!root["rhr_colours"]) fail(root, "rhr_colours", "missing (write rhr_colours: 1)");
    if (number(root["rhr_colours"], "rhr_colours") != 1) {
      fail(root["rhr_colours"], "rhr_colours", "unknown version (this reader knows 1)");
    }
    const YAML::Node list = root["classes"];
    if (!list) fail(root, "classes", "missing");
    if (!list.IsSequence() || list.size() == 0) fail(list, "classes", "expected a non-empty list");
    if (list.size() > kMaxClasses) {
      fail(list, "classes",
           "at most " + std::to_string(kMaxClasses) + " classes, found " +
               std::to_string(list.size()));
    }
    std::vector<ColourClass> out;
    std::set<std::string> names;
    for (std::size_t i = 0; i < list.size(); ++i) {
      const YAML::Node item = list[i];
      const std::string field = "classes[" + std::to_string(i) + "]";
      only_keys(item, field, {"name", "hue", "saturation", "value", "display"});
      ColourClass c;
      if (!item["name"] || !item["name"].IsScalar()) fail(item, field + ".name", "missing");
      c.name = item["name"].Scalar();
      const bool identifier = !c.name.empty() && c.name.size() <= 32 &&
                              std::all_of(c.name.begin(), c.name.end(), [](char ch) {
                                return std::islower(static_cast<unsigned char>(ch)) ||
                                       std::isdigit(static_cast<unsigned char>(ch)) || ch == '_';
                              });
      if (!identifier) {
        fail(item["name"], field + ".name",
             "'" + c.name + "' is not a class name (lower-case letters, digits, '_'; 1-32)");
      }
      if (!names.insert(c.name).second) {
        fail(item["name"], field + ".name", "class '" + c.name + "' is defined twice");
      }
      const std::string named = field + " (" + c.name + ")";
      if (item["hue"]) hue(item["hue"], named + ".hue", c);
      if (item["saturation"]) {
        std::tie(c.sat_lo, c.sat_hi) = channel(item["saturation"], named + ".saturation");
      }
      if (item["value"]) std::tie(c.val_lo, c.val_hi) = channel(item["value"], named + ".value");
      if (item["display"]) {
        const YAML::Node d = item["display"];
        if (!d.IsSequence() || d.size() != 3) fail(d, named + ".display", "expected [r, g, b]");
        for (std::size_t k = 0; k < 3; ++k) {
          const double v = number(d[k], named + ".display");
          if (v < 0 || v > 255) fail(d[k], named + ".display", "channels are 0..255");
          c.display_bgr[2 - k] = static_cast<std::uint8_t>(std::lround(v));
        }
      }
      out.push_back(std::move(c));
    }
    return out;
  }

 private:
  std::string source_;
};

}  // namespace

bool ColourClass::contains(double hue_deg, double sat, double val) const {
  if (sat < sat_lo || sat > sat_hi || val < val_lo || val > val_hi) return false;
  if (hue_width_deg >= 360) return true;
  double d = hue_deg - hue_lo_deg;
  if (d < 0) d += 360;
  return d < hue_width_deg;
}

std::vector<ColourClass> parse_colour_text(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << source;
    if (e.mark.line >= 0) os << ':' << e.mark.line + 1 << ':' << e.mark.column + 1;
    os << ": not valid YAML: " << e.msg;
    throw ColourError(os.str());
  }
  return Reader(source).classes(root);
}

std::vector<ColourClass> read_colour_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ColourError(path.string() + ": cannot open the colour file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_colour_text(ss.str(), path.string());
}

std::vector<ColourClass> select_classes(const std::vector<ColourClass>& all,
                                        const std::vector<std::string>& names,
                                        const std::string& field) {
  if (names.empty()) return all;
  std::vector<ColourClass> out;
  for (const auto& n : names) {
    const auto it =
        std::find_if(all.begin(), all.end(), [&](const ColourClass& c) { return c.name == n; });
    if (it == all.end()) {
      std::string known;
      for (const auto& c : all) known += (known.empty() ? "" : ", ") + c.name;
      throw ColourError(field + ": unknown colour class '" + n + "' (the colour file has " + known +
                        ")");
    }
    if (std::any_of(out.begin(), out.end(), [&](const ColourClass& c) { return c.name == n; })) {
      throw ColourError(field + ": colour class '" + n + "' is named twice");
    }
    out.push_back(*it);
  }
  return out;
}

void bgr_to_hsv(double b, double g, double r, double& hue_deg, double& sat, double& val) {
  const double mx = std::max({b, g, r});
  const double mn = std::min({b, g, r});
  const double diff = mx - mn;
  val = mx;
  sat = mx > 0 ? 255.0 * diff / mx : 0.0;
  if (diff <= 0) {
    hue_deg = 0;
    return;
  }
  double h;
  if (mx == r) {
    h = 60.0 * (g - b) / diff;
  } else if (mx == g) {
    h = 120.0 + 60.0 * (b - r) / diff;
  } else {
    h = 240.0 + 60.0 * (r - g) / diff;
  }
  if (h < 0) h += 360;
  if (h >= 360) h -= 360;
  hue_deg = h;
}

}  // namespace rhr::plugins::colour_blobs
