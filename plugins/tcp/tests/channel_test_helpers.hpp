#pragma once
// Helpers both tcp test files use (plain and TLS links).
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "rhr/sdk/transport.hpp"

namespace rhr::tcp_test {

// The PORT of "tcp:HOST:PORT" or "tls:HOST:PORT".
inline int port_of(const std::string& address) {
  return std::stoi(address.substr(address.rfind(':') + 1));
}

// Receives one message within 10 s (a test failure, and "", otherwise).
inline std::string receive_one(sdk::Channel& ch) {
  using namespace std::chrono_literals;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (std::chrono::steady_clock::now() < deadline) {
    sdk::Received r = ch.receive(100ms);
    if (r.status == sdk::Received::Message) return r.message;
    if (r.status == sdk::Received::Closed) {
      ADD_FAILURE() << "closed while waiting for a message";
      return {};
    }
  }
  ADD_FAILURE() << "no message within 10 s";
  return {};
}

}  // namespace rhr::tcp_test
