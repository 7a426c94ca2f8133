#pragma once
/// @file
/// Transports: the links between roles. A link carries whole messages (RCP lines, skill
/// notifications), in order, in both directions.

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rhr/sdk/component.hpp"

namespace rhr::sdk {

/// Raised for a link that cannot be set up: unknown or malformed address, address in
/// use, peer unreachable. The message names the address and the reason.
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Outcome of Channel::send.
enum class SendStatus {
  Sent,    ///< queued for delivery, in order
  Full,    ///< refused: the peer is not reading and the bounded queue is full
  Closed,  ///< refused: this end or the peer has closed
};

/// Outcome of Channel::receive.
struct Received {
  enum Status { Message, Timeout, Closed } status = Timeout;
  std::string message;  ///< valid when status == Message
};

/// Outcome of Channel::send_batch.
struct BatchSent {
  std::size_t sent = 0;                  ///< messages taken, from the first on
  SendStatus status = SendStatus::Sent;  ///< Sent when all were; else why messages[sent] was not
};

/// One end of an established link.
///
/// Contract (checked by the transport contract suite): messages arrive whole and in the
/// order sent, empty messages included; after the peer closes, messages already sent are
/// still delivered, then receive reports Closed and send reports Closed; memory stays
/// bounded when the peer does not read (send reports Full).
///
/// Interface 1.1 added send_batch() and wait_handle(), with defaults (send() in a loop; no
/// handle). A caller holding a channel of a transport built against 1.0
/// (ComponentInfo::interface_version) must not call them: its vtable has no such entries.
class Channel {
 public:
  virtual ~Channel();
  virtual SendStatus send(const std::string& message) = 0;
  /// Waits up to `timeout` for a message (zero: just polls).
  virtual Received receive(std::chrono::milliseconds timeout) = 0;
  /// Closes this end; idempotent.
  virtual void close() = 0;
  /// False once either end has closed.
  virtual bool is_open() const = 0;
  /// A description of the other end, for logs.
  virtual std::string peer() const = 0;

  // ---- interface 1.1 ----

  /// Sends `messages` in order, as that many send() calls would, stopping at the first one
  /// refused (Full or Closed). A transport may hand them to the system at once (one write
  /// for the lot), so a peer woken by the first finds the rest with it: a server answering
  /// one request with several lines should pass them here rather than send them one by one.
  /// Nothing waits for more to come: every message taken is on its way, as with send().
  /// A message the transport cannot carry at all (std::invalid_argument) should be refused
  /// before any of the batch is sent, as tcp does, so the caller can retry the others; the
  /// default, send() in a loop, has sent those before it.
  virtual BatchSent send_batch(const std::vector<std::string>& messages);
  /// A POSIX descriptor that polls readable (POLLIN) when receive() may have something
  /// new, so a host can wait on many channels with one poll(); -1 when the transport has
  /// none (the host then polls receive). Messages the channel has already read from it are
  /// not signalled: a host that stops taking messages before receive() reports Timeout
  /// must not wait on the descriptor. Only valid until the next call on the channel.
  virtual int wait_handle() const;
};

/// The listening end of a link, for the role that serves it.
class Listener {
 public:
  virtual ~Listener();
  /// Waits up to `timeout` for a peer; nullptr when none came.
  virtual std::unique_ptr<Channel> accept(std::chrono::milliseconds timeout) = 0;
  /// The address peers connect to (with any port chosen by the system filled in).
  virtual std::string address() const = 0;
  virtual void close() = 0;
};

/// A transport backend. The runtime makes one instance per link and process.
///
/// Threads: listen(), connect() and Listener::accept() may be called from different
/// threads at once; a Channel is used by one thread at a time, except close(), which any
/// thread may call.
class Transport : public Component {
 public:
  static constexpr Kind kind = Kind::Transport;
  static constexpr Version interface_version{1, 1};  ///< 1.1: Channel::send_batch, wait_handle
  static constexpr const char* interface_name = "rhr.transport";
  ~Transport() override;

  /// Starts listening on `address` (format is the backend's; see its README).
  virtual std::unique_ptr<Listener> listen(const std::string& address) = 0;
  /// Connects to a listening address; TransportError when nobody listens there within
  /// `timeout`.
  virtual std::unique_ptr<Channel> connect(const std::string& address,
                                           std::chrono::milliseconds timeout) = 0;
};

}  // namespace rhr::sdk
