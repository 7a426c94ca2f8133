#pragma once
// The little JSON the console writes for its page: objects of strings, numbers and
// booleans. Every string is escaped, and bytes that are not UTF-8 become U+FFFD, so a
// robot's text can neither break out of its string nor make the page drop the message.

#include <string>

namespace rhr::plugins::web {

/// `s` as a JSON string, quotes included.
std::string json_string(const std::string& s);
/// A finite number with up to 6 decimals; NaN and infinities as null.
std::string json_number(double v);

/// Builds one JSON object, key by key.
class JsonObject {
 public:
  JsonObject& add(const std::string& key, const std::string& value);
  JsonObject& add(const std::string& key, const char* value) {
    return add(key, std::string(value));
  }
  JsonObject& add(const std::string& key, double value);
  JsonObject& add(const std::string& key, int value) {
    return add(key, static_cast<double>(value));
  }
  JsonObject& add(const std::string& key, bool value);
  /// `json` is written as it is: an array or object built by the caller.
  JsonObject& raw(const std::string& key, const std::string& json);
  std::string str() const { return text_ + "}"; }

 private:
  void key(const std::string& k);
  std::string text_ = "{";
};

}  // namespace rhr::plugins::web
