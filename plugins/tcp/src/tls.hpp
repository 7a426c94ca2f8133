#pragma once
// TLS (OpenSSL 3) for tcp links: contexts, sessions on non-blocking sockets, handshakes.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include <openssl/ssl.h>

#include "options.hpp"

namespace rhr::plugins::tcp {

/// Largest certificate, key or CA file (PEM) accepted.
constexpr std::uintmax_t kMaxPemBytes = 16u << 20;

/// Most plaintext bytes one TLS record carries.
constexpr std::size_t kTlsRecord = 16384;

/// Frees an SSL session.
struct SslFree {
  void operator()(SSL* s) const { SSL_free(s); }
};
/// An owned SSL session.
using SslPtr = std::unique_ptr<SSL, SslFree>;

/// A TLS context and the BIO method its sessions' sockets use; shared by the listener or
/// client that made it and every link of it, so that neither goes while a session uses it.
struct TlsContext {
  TlsContext() = default;
  TlsContext(const TlsContext&) = delete;
  TlsContext& operator=(const TlsContext&) = delete;
  ~TlsContext() {
    SSL_CTX_free(ctx);
    BIO_meth_free(bio);
  }
  SSL_CTX* ctx = nullptr;
  BIO_METHOD* bio = nullptr;
};
/// A context as its users share it.
using SslCtxPtr = std::shared_ptr<const TlsContext>;

/// A context for one side of a link: TLS 1.2 at least (1.3 preferred, as OpenSSL does), no
/// renegotiation, partial writes (a record at a time, so the queue advances as records go).
/// `server`: a listener's, with its certificate; `given` is the address, for messages.
/// Throws sdk::TransportError on a missing, unreadable or unusable file.
SslCtxPtr make_tls_context(const TlsOptions& t, bool server, const std::string& given);

/// A session of `ctx` on socket `fd`; null (with the reason queued) when OpenSSL fails.
SslPtr new_session(const TlsContext& ctx, int fd);

/// Empties this thread's OpenSSL error queue into one line of reasons.
std::string ssl_reasons();

/// What one handshake step ended with: done, waiting for the socket, or failed.
enum class Step { Done, WantRead, WantWrite, Failed };

/// One step of a handshake on a non-blocking socket; on Failed, `*why` says why.
Step handshake_step(SSL* ssl, std::string* why);

/// A client's handshake on the connected non-blocking socket `fd`, within `deadline`
/// (`budget` is its length, for the message of a timeout). `name` is what the listener's
/// certificate must be for (a DNS name, sent as SNI, or an IP); `peer` names the listener
/// in messages. Throws sdk::TransportError when it fails or times out.
SslPtr client_handshake(int fd, const TlsContext& ctx, const TlsOptions& t, const std::string& name,
                        const std::string& peer, Clock::time_point deadline,
                        std::chrono::milliseconds budget);

/// The protocol version and cipher of an established session.
std::string tls_summary(SSL* ssl);

}  // namespace rhr::plugins::tcp
