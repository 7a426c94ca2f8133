// libFuzzer target for the RCP parser: any bytes must give a command or a ParseError,
// never a crash, hang or leak; what parses must format to a canonical line that parses
// back to the same command, and errors must point inside the line with printable text.
// The input read as one token must also be a name and a number exactly when parse() takes
// it as a strategy and as a coordinate.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>

#include "rhr/sdk/rcp.hpp"

namespace rcp = rhr::sdk::rcp;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  for (const std::size_t limit : {rcp::kMaxLine, std::size_t{64}}) {
    const rcp::ParseResult r = rcp::parse(line, limit);
    if (!r) {
      const rcp::ParseError& e = r.error();
      if (e.code != rcp::code::kSyntax && e.code != rcp::code::kBadArgument &&
          e.code != rcp::code::kLineTooLong) {
        std::abort();
      }
      if (e.column < 1 || (e.code != rcp::code::kLineTooLong && e.column > size + 1)) std::abort();
      for (char c : e.message) {
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) std::abort();
      }
      continue;
    }
    std::string canonical;
    try {
      canonical = rcp::format(r.value());
    } catch (const std::invalid_argument&) {
      std::abort();  // everything parse accepts must be writable
    }
    const rcp::ParseResult again = rcp::parse(canonical);
    if (!again || !(again.value() == r.value())) std::abort();
    if (rcp::format(again.value()) != canonical) std::abort();
    (void)rcp::verb_of(line);
  }

  const std::string token(line);
  const rcp::ParseResult strategy = rcp::parse("USE STRATEGY FOR 1 " + token);
  const bool is_strategy =
      strategy && std::get<rcp::UseStrategy>(strategy.value()).strategy == token;
  if (rcp::is_name(line) != is_strategy) std::abort();
  if (token.find_first_of(" \t") == std::string::npos) {
    const std::optional<double> number = rcp::parse_number(line);
    const rcp::ParseResult position = rcp::parse("POSITION " + token + " 0 0");
    if (number && std::abs(*number) <= rcp::kMaxCoordinate) {
      if (!position || std::get<rcp::Position>(position.value()).x.value != *number) std::abort();
    } else if (position) {
      std::abort();  // a coordinate that is no number, or one out of range
    }
  }
  return 0;
}
