// libFuzzer target for the RCP parser: any bytes must give a command or a ParseError,
// never a crash, hang or leak; what parses must format to a canonical line that parses
// back to the same command, and errors must point inside the line with printable text.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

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
  return 0;
}
