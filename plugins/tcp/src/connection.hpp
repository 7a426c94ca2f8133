#pragma once
// One tcp link: the state its caller's thread and the I/O thread share, its output queue,
// and its framing both ways (frames written to the socket, messages cut out of what is
// read).
#include <poll.h>

#include <chrono>
#include <cstddef>
#include <deque>
#include <memory>
#include <mutex>
#include <string>

#include "options.hpp"
#include "tls.hpp"

namespace rhr::plugins::tcp {

/// The state both the caller's thread and the I/O thread touch, behind `mutex`. The socket
/// is closed only when the last owner lets go, so neither thread ever sees its number
/// reused.
struct Conn {
  /// A link on the connected socket `socket_fd` (owned from now on) to `peer_name`;
  /// `address` is what a client reconnects to, `session` the TLS session of a TLS link.
  Conn(int socket_fd, Options o, std::string peer_name, std::string address, bool client,
       SslPtr session = nullptr);
  ~Conn();
  Conn(const Conn&) = delete;
  Conn& operator=(const Conn&) = delete;

  enum class State { Open, Lost, Closed };

  std::mutex mutex;
  int fd;
  const Options opts;
  const std::string peer;
  const std::string target;  // what a client reconnects to
  const bool is_client;
  const bool tls;  // the link runs TLS: every use of `tls_link` is under `mutex`

  // TLS only (a plain link holds a null pointer, not these). The socket never blocks.
  struct TlsLink {
    SslCtxPtr ctx;     // its context (a client's reconnect handshakes with it); before
                       // `ssl`, so that it outlives it (the BIO method is the context's)
    SslPtr ssl;        // the session (replaced by a reconnect)
    std::string name;  // client: the name the listener's certificate must be for
    // Small queued frames are handed to TLS together, copied here, one record's worth at a
    // time: [stage_off, size) are not yet taken. A write that must be repeated (WANT_READ,
    // WANT_WRITE) is repeated with the same bytes, which the stage and the queue keep.
    std::string stage;
    std::size_t stage_off = 0;
    short write_wait = POLLOUT;  // what a blocked TLS write waits for
    bool shutdown_sent = false;  // our close_notify is out
  };
  const std::unique_ptr<TlsLink> tls_link;

  State state = State::Open;
  bool local_closed = false;  // close() was called
  bool peer_closed = false;   // goodbye or EOF seen: no more input
  bool write_shut = false;    // our FIN is out
  bool draining = false;      // after our FIN: reading until the peer's EOF
  Clock::time_point linger_deadline{};

  // Outbound: whole frames; the first one may be partly written.
  std::deque<std::string> out;
  std::size_t out_offset = 0;
  std::size_t out_bytes = 0;
  bool registered = false;  // on the I/O thread's list

  // Reconnect (client side, after a loss without goodbye).
  Clock::time_point lost_at{};
  Clock::time_point next_attempt{};
  int connecting_fd = -1;
  std::chrono::milliseconds backoff{50};

  // Inbound, touched by the caller's thread only: bytes [in_pos, in_end) of in_buf are
  // read and not yet handed on. Allocated at the first read.
  std::unique_ptr<char[]> in_buf;
  std::size_t in_cap = 0;
  std::size_t in_pos = 0;
  std::size_t in_end = 0;
  bool read_filled = false;        // the last recv filled the buffer: more is likely waiting
  Clock::time_point drained_at{};  // the last recv took all the kernel had, at this time
  bool discarding_line = false;
  bool in_reset = false;     // set under `mutex` on a loss: the caller drops what it holds
  short read_wait = POLLIN;  // what the next read waits for (TLS: a read may need a write)

  /// Whether the link still takes messages: not closed by either end.
  bool open_for_send() const { return !local_closed && !peer_closed && state != State::Closed; }

  // Output: all but frame_of with `mutex` held.

  /// Writes queued frames until done or the kernel is full. False on a broken link.
  bool flush_locked();

  /// TLS: our close_notify, once (best effort: a full socket or a broken link ends it).
  /// False while it waits for the socket to take it.
  bool tls_shutdown_locked();

  /// The link broke without the peer's goodbye: a client that reconnects goes to Lost,
  /// any other link to Closed.
  void lost_locked();

  /// The frame of one message in this link's framing.
  std::string frame_of(const std::string& message) const;

  /// Writes frames of msgs[0, count) to the socket until done or the kernel is full, with
  /// `mutex` held and nothing queued. On return msgs[0, *next) are wholly written and
  /// *written bytes of the next one's frame. False on a broken link.
  bool write_direct(const std::string* msgs, std::size_t count, std::size_t* next,
                    std::size_t* written);

  // Input, on the caller's thread (each takes `mutex` where it touches shared state).

  /// Cuts one message off the inbound buffer, if a whole one is there. A goodbye frame, or
  /// a frame beyond max_message (logged), ends the input and is answered with our FIN.
  bool take_message(std::string* message);

  /// One recv on `socket_fd` of everything the kernel holds (up to the buffer's free
  /// space); `wait`: for up to kWakeSlice when nothing is there. True when bytes came; false
  /// when none were there, or on EOF or error (the state says which).
  bool read_some(int socket_fd, bool wait = false);

 private:
  bool tls_flush_locked();
  bool read_tls(std::size_t room);
  void took(std::size_t n);
  void peer_gone();
  void log_protocol_error(const std::string& what);
};

}  // namespace rhr::plugins::tcp
