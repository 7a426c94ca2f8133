#include "tls.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>

#include <openssl/err.h>
#include <openssl/x509v3.h>

#include "rhr/sdk/paths.hpp"
#include "rhr/sdk/transport.hpp"

namespace rhr::plugins::tcp {

namespace {

// OpenSSL's socket BIO writes with write(), which raises SIGPIPE on a link the peer has
// reset and would end the process; this one sends with MSG_NOSIGNAL (and never blocks).
// The socket's number is the BIO's data.
int bio_fd(BIO* b) { return static_cast<int>(reinterpret_cast<std::intptr_t>(BIO_get_data(b))); }

int bio_write(BIO* b, const char* data, int len) {
  BIO_clear_retry_flags(b);
  const ssize_t n =
      ::send(bio_fd(b), data, static_cast<std::size_t>(len), MSG_NOSIGNAL | MSG_DONTWAIT);
  if (n >= 0) return static_cast<int>(n);
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) BIO_set_retry_write(b);
  return -1;
}

int bio_read(BIO* b, char* data, int len) {
  BIO_clear_retry_flags(b);
  const ssize_t n = ::recv(bio_fd(b), data, static_cast<std::size_t>(len), MSG_DONTWAIT);
  if (n >= 0) return static_cast<int>(n);  // 0: EOF
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) BIO_set_retry_read(b);
  return -1;
}

long bio_ctrl(BIO*, int cmd, long, void*) { return cmd == BIO_CTRL_FLUSH ? 1 : 0; }

// Throws unless `path` is a regular file that can be read; `what` names the parameter. Looks
// at its status only, so a FIFO named as a certificate is refused instead of waited on.
void require_readable(const std::string& path, const char* what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw sdk::TransportError(std::string("tcp: cannot read ") + what + " file '" + path +
                              "': " + errno_text(errno));
  }
  if (const std::string why = sdk::data_file_problem(path, kMaxPemBytes); !why.empty()) {
    throw sdk::TransportError(std::string("tcp: cannot read ") + what + " file '" + path +
                              "': " + why);
  }
}

// Loads a certificate chain and its private key into `ctx`; the key defaults to the
// certificate's file (one PEM holding both).
void load_identity(SSL_CTX* ctx, const std::string& cert, const std::string& key,
                   const char* cert_param, const char* key_param) {
  require_readable(cert, cert_param);
  ERR_clear_error();
  if (SSL_CTX_use_certificate_chain_file(ctx, cert.c_str()) != 1) {
    throw sdk::TransportError(std::string("tcp: ") + cert_param + " file '" + cert +
                              "' holds no usable PEM certificate: " + ssl_reasons());
  }
  const std::string& key_file = key.empty() ? cert : key;
  require_readable(key_file, key.empty() ? cert_param : key_param);
  if (SSL_CTX_use_PrivateKey_file(ctx, key_file.c_str(), SSL_FILETYPE_PEM) != 1) {
    const std::string why = ssl_reasons();
    if (why.find("key values mismatch") != std::string::npos) {
      throw sdk::TransportError(std::string("tcp: the private key in '") + key_file +
                                "' does not match the certificate in '" + cert + "' (" + key_param +
                                " and " + cert_param + "): " + why);
    }
    throw sdk::TransportError(std::string("tcp: ") + (key.empty() ? cert_param : key_param) +
                              " file '" + key_file + "' holds no usable PEM private key" +
                              (key.empty() ? std::string(" (set ") + key_param + ")" : "") + ": " +
                              why);
  }
  if (SSL_CTX_check_private_key(ctx) != 1) {
    throw sdk::TransportError(std::string("tcp: the private key in '") + key_file +
                              "' does not match the certificate in '" + cert + "' (" + key_param +
                              " and " + cert_param + "): " + ssl_reasons());
  }
}

// Why a handshake failed, from the verify result and the error queue (emptied).
std::string handshake_failure(SSL* ssl, int err, int saved_errno) {
  const long verify = SSL_get_verify_result(ssl);
  std::string reasons = ssl_reasons();
  if (verify != X509_V_OK && (SSL_get_verify_mode(ssl) & SSL_VERIFY_PEER)) {
    return "certificate verify failed: " + std::string(X509_verify_cert_error_string(verify));
  }
  if (reasons.empty()) {
    if (err == SSL_ERROR_SYSCALL && saved_errno != 0) return errno_text(saved_errno);
    return "the peer closed the connection during the handshake";
  }
  return reasons;
}

bool is_ip_literal(const std::string& host) {
  in6_addr a6{};
  in_addr a4{};
  return inet_pton(AF_INET, host.c_str(), &a4) == 1 || inet_pton(AF_INET6, host.c_str(), &a6) == 1;
}

}  // namespace

SslCtxPtr make_tls_context(const TlsOptions& t, bool server, const std::string& given) {
  ERR_clear_error();
  auto tls = std::make_shared<TlsContext>();
  tls->ctx = SSL_CTX_new(TLS_method());
  tls->bio = BIO_meth_new(BIO_TYPE_SOURCE_SINK | (BIO_TYPE_START + 42), "rhr tcp socket");
  if (!tls->ctx || !tls->bio || BIO_meth_set_write(tls->bio, bio_write) != 1 ||
      BIO_meth_set_read(tls->bio, bio_read) != 1 || BIO_meth_set_ctrl(tls->bio, bio_ctrl) != 1) {
    throw sdk::TransportError("tcp: cannot set up TLS: " + ssl_reasons());
  }
  SSL_CTX* c = tls->ctx;
  SSL_CTX_set_min_proto_version(c, TLS1_2_VERSION);
  SSL_CTX_set_options(c, SSL_OP_NO_RENEGOTIATION);
  SSL_CTX_set_mode(c, SSL_MODE_ENABLE_PARTIAL_WRITE | SSL_MODE_ACCEPT_MOVING_WRITE_BUFFER);
  // One recv takes all the socket holds (up to OpenSSL's buffer), not a record's header and
  // then its body: a round trip costs a read, not two.
  SSL_CTX_set_read_ahead(c, 1);
  if (server) {
    if (t.cert.empty()) {
      throw sdk::TransportError("tcp: cannot listen on '" + given +
                                "' with TLS: set tls_cert (the listener's PEM certificate "
                                "chain) and tls_key (its private key)");
    }
    load_identity(c, t.cert, t.key, "tls_cert", "tls_key");
    // No session resumption, in any version: nothing to keep per client, and no TLS 1.2
    // resumption that mutual TLS would refuse for want of a session id context.
    SSL_CTX_set_num_tickets(c, 0);
    SSL_CTX_set_options(c, SSL_OP_NO_TICKET);
    SSL_CTX_set_session_cache_mode(c, SSL_SESS_CACHE_OFF);
    if (t.verify_client) {
      if (t.ca.empty()) {
        throw sdk::TransportError("tcp: cannot listen on '" + given +
                                  "': tls_verify_client needs tls_ca (the CA that signs the "
                                  "clients' certificates)");
      }
      require_readable(t.ca, "tls_ca");
      if (SSL_CTX_load_verify_locations(c, t.ca.c_str(), nullptr) != 1) {
        throw sdk::TransportError("tcp: tls_ca file '" + t.ca +
                                  "' holds no usable PEM certificate: " + ssl_reasons());
      }
      // Tells clients which CAs are accepted, so one holding several certificates can choose.
      if (STACK_OF(X509_NAME)* names = SSL_load_client_CA_file(t.ca.c_str())) {
        SSL_CTX_set_client_CA_list(c, names);
      }
      SSL_CTX_set_verify(c, SSL_VERIFY_PEER | SSL_VERIFY_FAIL_IF_NO_PEER_CERT, nullptr);
    } else {
      SSL_CTX_set_verify(c, SSL_VERIFY_NONE, nullptr);
    }
  } else {
    if (!t.client_cert.empty()) {
      load_identity(c, t.client_cert, t.client_key, "tls_client_cert", "tls_client_key");
    }
    if (t.verify_server) {
      if (!t.ca.empty()) {
        require_readable(t.ca, "tls_ca");
        if (SSL_CTX_load_verify_locations(c, t.ca.c_str(), nullptr) != 1) {
          throw sdk::TransportError("tcp: tls_ca file '" + t.ca +
                                    "' holds no usable PEM certificate: " + ssl_reasons());
        }
      } else if (SSL_CTX_set_default_verify_paths(c) != 1) {
        throw sdk::TransportError(
            "tcp: the system's CA certificates cannot be loaded (set "
            "tls_ca): " +
            ssl_reasons());
      }
      SSL_CTX_set_verify(c, SSL_VERIFY_PEER, nullptr);
    } else {
      SSL_CTX_set_verify(c, SSL_VERIFY_NONE, nullptr);
    }
  }
  ERR_clear_error();
  return tls;
}

SslPtr new_session(const TlsContext& ctx, int fd) {
  SslPtr ssl(SSL_new(ctx.ctx));
  if (!ssl) return nullptr;
  BIO* b = BIO_new(ctx.bio);
  if (!b) return nullptr;
  BIO_set_data(b, reinterpret_cast<void*>(static_cast<std::intptr_t>(fd)));
  BIO_set_init(b, 1);
  SSL_set_bio(ssl.get(), b, b);  // the session owns it, for both directions
  return ssl;
}

std::string ssl_reasons() {
  std::string out;
  const char* data = nullptr;
  int flags = 0;
  for (unsigned long e; (e = ERR_get_error_all(nullptr, nullptr, nullptr, &data, &flags)) != 0;) {
    const char* reason = ERR_reason_error_string(e);
    std::string one = reason ? reason : "OpenSSL error " + std::to_string(ERR_GET_REASON(e));
    if (data && (flags & ERR_TXT_STRING) && *data) one += " (" + std::string(data) + ")";
    if (out.find(one) != std::string::npos) continue;
    if (!out.empty()) out += "; ";
    out += one;
  }
  return out;
}

Step handshake_step(SSL* ssl, std::string* why) {
  ERR_clear_error();
  errno = 0;
  const int rc = SSL_do_handshake(ssl);
  if (rc == 1) return Step::Done;
  const int saved_errno = errno;
  const int err = SSL_get_error(ssl, rc);
  if (err == SSL_ERROR_WANT_READ) return Step::WantRead;
  if (err == SSL_ERROR_WANT_WRITE) return Step::WantWrite;
  *why = handshake_failure(ssl, err, saved_errno);
  return Step::Failed;
}

SslPtr client_handshake(int fd, const TlsContext& ctx, const TlsOptions& t, const std::string& name,
                        const std::string& peer, Clock::time_point deadline,
                        std::chrono::milliseconds budget) {
  ERR_clear_error();
  SslPtr ssl = new_session(ctx, fd);
  if (!ssl) throw sdk::TransportError("tcp: TLS with " + peer + ": SSL_new: " + ssl_reasons());
  SSL_set_connect_state(ssl.get());
  const bool ip = is_ip_literal(name);
  if (!ip && !name.empty() && name != "*") {  // SNI (SSL_set_tlsext_host_name, without its C cast)
    SSL_ctrl(ssl.get(), SSL_CTRL_SET_TLSEXT_HOSTNAME, TLSEXT_NAMETYPE_host_name,
             const_cast<char*>(name.c_str()));
  }
  if (t.verify_server) {
    if (name.empty() || name == "*") {
      throw sdk::TransportError("tcp: TLS with " + peer +
                                ": no name to verify the listener's certificate against (set "
                                "tls_server_name)");
    }
    X509_VERIFY_PARAM* vp = SSL_get0_param(ssl.get());
    const int ok = ip ? X509_VERIFY_PARAM_set1_ip_asc(vp, name.c_str())
                      : X509_VERIFY_PARAM_set1_host(vp, name.c_str(), 0);
    if (ok != 1) {
      throw sdk::TransportError("tcp: TLS with " + peer + ": cannot check the name '" + name +
                                "': " + ssl_reasons());
    }
  }
  for (;;) {
    std::string why;
    const Step s = handshake_step(ssl.get(), &why);
    if (s == Step::Done) return ssl;
    if (s == Step::Failed) {
      std::string hint;
      if (why.find("hostname mismatch") != std::string::npos ||
          why.find("IP address mismatch") != std::string::npos) {
        hint = " (the certificate is not for '" + name + "'; see tls_server_name)";
      } else if (why.find("certificate verify failed") != std::string::npos) {
        hint = t.ca.empty() ? " (verified against the system's CAs; set tls_ca)"
                            : " (verified against tls_ca '" + t.ca + "')";
      } else if (why.find("wrong version number") != std::string::npos ||
                 why.find("closed the connection") != std::string::npos ||
                 why.find("unexpected eof") != std::string::npos) {
        hint = " (is the listener a plaintext tcp one? both ends need tls)";
      }
      throw sdk::TransportError("tcp: TLS handshake with " + peer + " failed: " + why + hint);
    }
    const int wait = remaining_ms(deadline);
    if (wait <= 0) {
      throw sdk::TransportError("tcp: TLS handshake with " + peer + " timed out after " +
                                std::to_string(budget.count()) +
                                " ms (no TLS answer: is the listener a plaintext tcp one? "
                                "both ends need tls)");
    }
    pollfd p{fd, static_cast<short>(s == Step::WantRead ? POLLIN : POLLOUT), 0};
    ::poll(&p, 1, wait);
  }
}

std::string tls_summary(SSL* ssl) {
  return std::string(SSL_get_version(ssl)) + " " + SSL_get_cipher_name(ssl);
}

}  // namespace rhr::plugins::tcp
