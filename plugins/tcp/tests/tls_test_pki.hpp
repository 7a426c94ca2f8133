#pragma once
// A throwaway public-key infrastructure for the TLS tests, made with the OpenSSL API at
// test time (no key material is committed, no `openssl` command is needed): a CA, a
// listener certificate for localhost and 127.0.0.1 (subjectAltName), a client certificate,
// and a second, unrelated CA with a client certificate of its own.
#include <string>

namespace rhr::tcp_test {

struct TestPki {
  std::string dir;
  std::string ca;           // CA certificate (PEM)
  std::string server_cert;  // leaf for DNS:localhost, IP:127.0.0.1, signed by ca
  std::string server_key;
  std::string client_cert;  // leaf for "operator", clientAuth, signed by ca
  std::string client_key;
  std::string other_ca;           // an unrelated CA
  std::string other_client_cert;  // a client leaf signed by other_ca
  std::string other_client_key;
};

/// Writes the files into `dir` (created if missing; keys mode 0600). Throws
/// std::runtime_error with OpenSSL's reason on failure.
TestPki write_test_pki(const std::string& dir);

}  // namespace rhr::tcp_test
