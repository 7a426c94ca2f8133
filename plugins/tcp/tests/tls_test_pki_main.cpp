// rhr_tcp_test_pki DIR: writes the throwaway test PKI (tls_test_pki.hpp) into DIR, for the
// transport contract suite's run over TLS (a CTest fixture).
#include <cstdio>
#include <exception>

#include "tls_test_pki.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: rhr_tcp_test_pki DIR\n");
    return 2;
  }
  try {
    const auto pki = rhr::tcp_test::write_test_pki(argv[1]);
    std::printf("test PKI in %s\n", pki.dir.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
