// See tls_test_pki.hpp. EC P-256 keys: generating them takes microseconds, not the tenths
// of a second RSA keys would.
#include "tls_test_pki.hpp"

#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

namespace rhr::tcp_test {
namespace {

struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
struct CertFree {
  void operator()(X509* x) const { X509_free(x); }
};
using Key = std::unique_ptr<EVP_PKEY, KeyFree>;
using Cert = std::unique_ptr<X509, CertFree>;

[[noreturn]] void fail(const std::string& what) {
  char reason[256] = "";
  const unsigned long e = ERR_get_error();
  if (e != 0) ERR_error_string_n(e, reason, sizeof reason);
  ERR_clear_error();
  throw std::runtime_error("test PKI: " + what + ": " + reason);
}

Key new_key() {
  Key k(EVP_EC_gen("P-256"));
  if (!k) fail("EVP_EC_gen");
  return k;
}

void add_extension(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (!ext) fail(std::string("extension ") + OBJ_nid2sn(nid) + "=" + value);
  const int ok = X509_add_ext(cert, ext, -1);
  X509_EXTENSION_free(ext);
  if (ok != 1) fail("X509_add_ext");
}

enum class Role { Ca, Server, Client };

// A certificate for `key` named `cn`, signed by issuer (itself when issuer is null).
Cert make_cert(EVP_PKEY* key, const char* cn, Role role, X509* issuer, EVP_PKEY* issuer_key,
               long serial, const char* alt_names = nullptr) {
  Cert x(X509_new());
  if (!x) fail("X509_new");
  X509_set_version(x.get(), 2);  // v3
  ASN1_INTEGER_set(X509_get_serialNumber(x.get()), serial);
  X509_gmtime_adj(X509_getm_notBefore(x.get()), -3600);
  X509_gmtime_adj(X509_getm_notAfter(x.get()), 7L * 24 * 3600);
  X509_set_pubkey(x.get(), key);
  X509_NAME* name = X509_get_subject_name(x.get());
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>("rhr tests"), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC, reinterpret_cast<const unsigned char*>(cn),
                             -1, -1, 0);
  X509* signer = issuer ? issuer : x.get();
  X509_set_issuer_name(x.get(), X509_get_subject_name(signer));
  add_extension(x.get(), signer, NID_subject_key_identifier, "hash");
  add_extension(x.get(), signer, NID_authority_key_identifier, "keyid:always");
  if (role == Role::Ca) {
    add_extension(x.get(), signer, NID_basic_constraints, "critical,CA:TRUE");
    add_extension(x.get(), signer, NID_key_usage, "critical,keyCertSign,cRLSign");
  } else {
    add_extension(x.get(), signer, NID_basic_constraints, "critical,CA:FALSE");
    add_extension(x.get(), signer, NID_key_usage, "critical,digitalSignature");
    add_extension(x.get(), signer, NID_ext_key_usage,
                  role == Role::Server ? "serverAuth" : "clientAuth");
  }
  if (alt_names) add_extension(x.get(), signer, NID_subject_alt_name, alt_names);
  if (X509_sign(x.get(), issuer_key ? issuer_key : key, EVP_sha256()) <= 0) fail("X509_sign");
  return x;
}

void write_cert(const std::string& path, X509* cert) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("test PKI: cannot write " + path);
  const int ok = PEM_write_X509(f, cert);
  std::fclose(f);
  if (ok != 1) fail("PEM_write_X509 " + path);
}

void write_key(const std::string& path, EVP_PKEY* key) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("test PKI: cannot write " + path);
  ::chmod(path.c_str(), 0600);
  const int ok = PEM_write_PrivateKey(f, key, nullptr, nullptr, 0, nullptr, nullptr);
  std::fclose(f);
  if (ok != 1) fail("PEM_write_PrivateKey " + path);
}

}  // namespace

TestPki write_test_pki(const std::string& dir) {
  std::filesystem::create_directories(dir);
  TestPki p;
  p.dir = dir;
  const auto at = [&](const char* name) { return (std::filesystem::path(dir) / name).string(); };
  p.ca = at("ca.pem");
  p.server_cert = at("server.pem");
  p.server_key = at("server.key");
  p.client_cert = at("client.pem");
  p.client_key = at("client.key");
  p.other_ca = at("other-ca.pem");
  p.other_client_cert = at("other-client.pem");
  p.other_client_key = at("other-client.key");

  Key ca_key = new_key();
  Cert ca = make_cert(ca_key.get(), "rhr test CA", Role::Ca, nullptr, nullptr, 1);
  Key server_key = new_key();
  Cert server = make_cert(server_key.get(), "localhost", Role::Server, ca.get(), ca_key.get(), 2,
                          "DNS:localhost,IP:127.0.0.1,IP:::1");
  Key client_key = new_key();
  Cert client = make_cert(client_key.get(), "operator", Role::Client, ca.get(), ca_key.get(), 3);
  Key other_ca_key = new_key();
  Cert other_ca = make_cert(other_ca_key.get(), "unrelated CA", Role::Ca, nullptr, nullptr, 4);
  Key other_client_key = new_key();
  Cert other_client = make_cert(other_client_key.get(), "intruder", Role::Client, other_ca.get(),
                                other_ca_key.get(), 5);

  write_cert(p.ca, ca.get());
  write_cert(p.server_cert, server.get());
  write_key(p.server_key, server_key.get());
  write_cert(p.client_cert, client.get());
  write_key(p.client_key, client_key.get());
  write_cert(p.other_ca, other_ca.get());
  write_cert(p.other_client_cert, other_client.get());
  write_key(p.other_client_key, other_client_key.get());
  return p;
}

}  // namespace rhr::tcp_test
