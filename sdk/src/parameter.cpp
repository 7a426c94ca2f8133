#include "rhr/sdk/parameter.hpp"

#include <cmath>
#include <sstream>

namespace rhr::sdk {

const char* to_string(ParamType type) {
  switch (type) {
    case ParamType::Bool:
      return "bool";
    case ParamType::Int:
      return "int";
    case ParamType::Double:
      return "double";
    case ParamType::String:
      return "string";
    case ParamType::Vector:
      return "vector";
    case ParamType::StringList:
      return "string list";
  }
  return "?";
}

namespace {
std::string format_double(double v) {
  std::ostringstream os;
  os.precision(15);
  os << v;
  return os.str();
}
}  // namespace

std::string to_string(const ParamValue& value) {
  struct Visitor {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return format_double(d); }
    std::string operator()(const std::string& s) const { return "\"" + s + "\""; }
    std::string operator()(const std::vector<double>& v) const {
      std::string out = "[";
      for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + format_double(v[i]);
      return out + "]";
    }
    std::string operator()(const std::vector<std::string>& v) const {
      std::string out = "[";
      for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", \"" : "\"") + v[i] + "\"";
      return out + "]";
    }
  };
  return std::visit(Visitor{}, value);
}

namespace {
ParamSpec make(std::string name, ParamType type, std::optional<ParamValue> def) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = type;
  s.default_value = std::move(def);
  return s;
}
}  // namespace

ParamSpec ParamSpec::boolean(std::string name, bool v) {
  return make(std::move(name), ParamType::Bool, ParamValue{v});
}
ParamSpec ParamSpec::integer(std::string name, std::int64_t v) {
  return make(std::move(name), ParamType::Int, ParamValue{v});
}
ParamSpec ParamSpec::real(std::string name, double v) {
  return make(std::move(name), ParamType::Double, ParamValue{v});
}
ParamSpec ParamSpec::text(std::string name, std::string v) {
  return make(std::move(name), ParamType::String, ParamValue{std::move(v)});
}
ParamSpec ParamSpec::choice(std::string name, std::vector<std::string> choices, std::string v) {
  ParamSpec s = make(std::move(name), ParamType::String, ParamValue{std::move(v)});
  s.choices = std::move(choices);
  return s;
}
ParamSpec ParamSpec::vector(std::string name, std::vector<double> v) {
  return make(std::move(name), ParamType::Vector, ParamValue{std::move(v)});
}
ParamSpec ParamSpec::texts(std::string name, std::vector<std::string> v) {
  return make(std::move(name), ParamType::StringList, ParamValue{std::move(v)});
}
ParamSpec ParamSpec::required(std::string name, ParamType type) {
  return make(std::move(name), type, std::nullopt);
}

std::string ParamSpec::check(const ParamValue& value) const {
  auto range_problem = [this](double v) -> std::string {
    if (!std::isfinite(v)) return "value " + format_double(v) + " is not finite";
    if ((min && v < *min) || (max && v > *max)) {
      std::string bounds = "[" + (min ? format_double(*min) : std::string("-inf")) + ", " +
                           (max ? format_double(*max) : std::string("inf")) + "]";
      return "value " + format_double(v) + " is outside " + bounds;
    }
    return {};
  };
  switch (type) {
    case ParamType::Bool:
      if (!std::holds_alternative<bool>(value)) return "expected a bool";
      return {};
    case ParamType::Int:
      if (const auto* i = std::get_if<std::int64_t>(&value)) {
        return range_problem(static_cast<double>(*i));
      }
      return "expected an int";
    case ParamType::Double:
      if (const auto* d = std::get_if<double>(&value)) return range_problem(*d);
      if (const auto* i = std::get_if<std::int64_t>(&value)) {
        return range_problem(static_cast<double>(*i));
      }
      return "expected a number";
    case ParamType::String: {
      const auto* s = std::get_if<std::string>(&value);
      if (!s) return "expected a string";
      if (!choices.empty()) {
        for (const auto& c : choices) {
          if (c == *s) return {};
        }
        std::string list;
        for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
        return "'" + *s + "' is not one of: " + list;
      }
      return {};
    }
    case ParamType::Vector: {
      const auto* v = std::get_if<std::vector<double>>(&value);
      if (!v) return "expected a list of numbers";
      if (size && v->size() != *size) {
        return "expected " + std::to_string(*size) + " numbers, got " + std::to_string(v->size());
      }
      for (std::size_t i = 0; i < v->size(); ++i) {
        std::string p = range_problem((*v)[i]);
        if (!p.empty()) return "element " + std::to_string(i) + ": " + p;
      }
      return {};
    }
    case ParamType::StringList: {
      const auto* v = std::get_if<std::vector<std::string>>(&value);
      if (!v) return "expected a list of strings";
      if (size && v->size() != *size) {
        return "expected " + std::to_string(*size) + " strings, got " + std::to_string(v->size());
      }
      return {};
    }
  }
  return "unknown parameter type";
}

const ParamValue& Params::value(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw ParamError("parameter '" + name + "' is not set");
  return it->second;
}

double Params::get_double(const std::string& name) const {
  const ParamValue& v = value(name);
  if (const auto* d = std::get_if<double>(&v)) return *d;
  if (const auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  throw ParamError("parameter '" + name + "' is not a number");
}

void Params::apply_defaults(const std::vector<ParamSpec>& specs) {
  for (const auto& s : specs) {
    if (!has(s.name) && s.default_value) set(s.name, *s.default_value);
    // A Double declared parameter given as an integer literal is widened once here.
    if (s.type == ParamType::Double && has(s.name)) {
      if (const auto* i = std::get_if<std::int64_t>(&values_[s.name])) {
        values_[s.name] = static_cast<double>(*i);
      }
    }
  }
}

}  // namespace rhr::sdk
