#pragma once
/// @file
/// Parameters that a component declares, so that a role graph can be checked before
/// anything starts and `rhr describe` can print them.

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace rhr::sdk {

/// The type of a parameter's value as written in a role graph.
enum class ParamType {
  Bool,        ///< true / false
  Int,         ///< a whole number
  Double,      ///< a real number (an integer literal is accepted)
  String,      ///< a text; with choices, one of them
  Vector,      ///< a list of real numbers, optionally of fixed length
  StringList,  ///< a list of texts
};

/// Name of a type as users read it in errors and in `rhr describe`.
const char* to_string(ParamType type);

/// A parameter value. The alternative always matches the declared ParamType.
using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<double>,
                                std::vector<std::string>>;

/// Renders a value the way YAML would write it (for listings and messages).
std::string to_string(const ParamValue& value);

/// One declared parameter. Build it with the named constructors and chain the
/// refinements: `ParamSpec::real("rate_hz", 100).range(1, 1e4).doc("tick rate")`.
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::String;
  std::optional<ParamValue> default_value;  ///< absent: the graph must give it
  std::optional<double> min;                ///< numbers, and each element of a Vector
  std::optional<double> max;
  std::vector<std::string> choices;  ///< String: the only accepted values, if not empty
  std::optional<std::size_t> size;   ///< Vector and StringList: exact length, if set
  std::string unit;                  ///< e.g. "s", "m", "Hz"; empty when unitless
  std::string doc;                   ///< one sentence for users

  static ParamSpec boolean(std::string name, bool default_value);
  static ParamSpec integer(std::string name, std::int64_t default_value);
  static ParamSpec real(std::string name, double default_value);
  static ParamSpec text(std::string name, std::string default_value);
  static ParamSpec choice(std::string name, std::vector<std::string> choices,
                          std::string default_value);
  static ParamSpec vector(std::string name, std::vector<double> default_value);
  static ParamSpec texts(std::string name, std::vector<std::string> default_value);
  /// A parameter of `type` with no default: the graph must set it.
  static ParamSpec required(std::string name, ParamType type);

  ParamSpec& range(double lo, double hi) & {
    min = lo;
    max = hi;
    return *this;
  }
  ParamSpec&& range(double lo, double hi) && { return std::move(range(lo, hi)); }
  ParamSpec& at_least(double lo) & {
    min = lo;
    return *this;
  }
  ParamSpec&& at_least(double lo) && { return std::move(at_least(lo)); }
  ParamSpec& length(std::size_t n) & {
    size = n;
    return *this;
  }
  ParamSpec&& length(std::size_t n) && { return std::move(length(n)); }
  ParamSpec& in(std::string u) & {
    unit = std::move(u);
    return *this;
  }
  ParamSpec&& in(std::string u) && { return std::move(in(std::move(u))); }
  ParamSpec& describe(std::string text) & {
    doc = std::move(text);
    return *this;
  }
  ParamSpec&& describe(std::string text) && { return std::move(describe(std::move(text))); }

  /// Checks a value against type, range, choices and size. Returns an empty string when
  /// it is acceptable, otherwise the reason, phrased for a user.
  std::string check(const ParamValue& value) const;
};

/// Thrown when a component asks for a parameter that is absent or of another type: a
/// programming error in the component, since the runtime fills in every declared default.
class ParamError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

/// The validated parameters handed to a component at configure time: every declared
/// parameter is present (from the graph or its default) with its declared type.
class Params {
 public:
  Params() = default;

  void set(const std::string& name, ParamValue value) { values_[name] = std::move(value); }
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  const ParamValue& value(const std::string& name) const;
  const std::map<std::string, ParamValue>& values() const { return values_; }

  bool get_bool(const std::string& name) const { return get<bool>(name); }
  std::int64_t get_int(const std::string& name) const { return get<std::int64_t>(name); }
  /// A Double parameter; an Int value is widened.
  double get_double(const std::string& name) const;
  const std::string& get_string(const std::string& name) const { return get<std::string>(name); }
  const std::vector<double>& get_vector(const std::string& name) const {
    return get<std::vector<double>>(name);
  }
  const std::vector<std::string>& get_strings(const std::string& name) const {
    return get<std::vector<std::string>>(name);
  }

  /// Fills every declared parameter that is missing with its default.
  void apply_defaults(const std::vector<ParamSpec>& specs);

 private:
  template <class T>
  const T& get(const std::string& name) const {
    const ParamValue& v = value(name);
    if (const T* p = std::get_if<T>(&v)) return *p;
    throw ParamError("parameter '" + name + "' is not of the requested type");
  }
  std::map<std::string, ParamValue> values_;
};

}  // namespace rhr::sdk
