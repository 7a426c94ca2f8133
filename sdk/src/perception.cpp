#include "rhr/sdk/perception.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "rhr/sdk/store.hpp"

namespace rhr::sdk {
namespace {

std::vector<std::string> words(const std::string& text) {
  std::vector<std::string> out;
  std::string w;
  for (char c : text) {
    if (c == ',' || c == ' ' || c == '\t') {
      if (!w.empty()) out.push_back(w);
      w.clear();
    } else {
      w += c;
    }
  }
  if (!w.empty()) out.push_back(w);
  return out;
}

}  // namespace

CatalogueObject CatalogueObject::from_record(const ObjectRecord& record) {
  CatalogueObject o;
  o.id = record.id;
  o.name = record.name;
  const auto get = [&](const char* key) {
    const auto it = record.attributes.find(key);
    return it == record.attributes.end() ? std::string() : it->second;
  };
  o.colour = get("colour");
  o.part_colours = words(get("part_colours"));
  o.shape = get("shape");
  o.tag = get("tag");
  const std::string size = get("size");
  if (!size.empty()) {
    std::vector<double> v;
    for (const auto& w : words(size)) {
      std::size_t used = 0;
      double x = 0;
      try {
        x = std::stod(w, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != w.size() || !std::isfinite(x) || x < 0) {
        throw std::invalid_argument("object '" + record.id + "': attribute size: '" + size +
                                    "' is not one or three non-negative numbers (metres)");
      }
      v.push_back(x);
    }
    if (v.size() == 1) {
      o.size = Eigen::Vector3d::Constant(v[0]);
    } else if (v.size() == 3) {
      o.size = Eigen::Vector3d(v[0], v[1], v[2]);
    } else {
      throw std::invalid_argument("object '" + record.id + "': attribute size: '" + size +
                                  "' is not one or three non-negative numbers (metres)");
    }
  }
  return o;
}

}  // namespace rhr::sdk
