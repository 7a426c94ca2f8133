#include "rhr/core/roles/command_server.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "command_server_detail.hpp"

namespace rhr::core {

using namespace cs;

void CommandServer::connect(Session& s, std::uint64_t id, const rcp::Connect& c, double t_s) {
  if (s.connected) {
    ko(s, id, rcp::code::kBusy, "already connected as " + s.name + "; DISCONNECT first");
    return;
  }
  if (!options_.users) {
    // An open robot: the profile is the name; credentials, if any, name the user.
    const std::string name = c.user.empty() ? c.profile : c.user;
    connected(s, id, name, c.profile == "observer");
    return;
  }
  const UserDirectory& users = *options_.users;
  auto profile = users.profiles.find(c.profile);
  if (profile == users.profiles.end()) {
    ko(s, id, rcp::code::kRefused, "unknown profile '" + c.profile + "'");
    return;
  }
  if (c.user.empty()) {
    ko(s, id, rcp::code::kRefused,
       "this robot needs credentials: CONNECT <profile> <user> <password>");
    return;
  }
  // Backoff after failed logins, the same for a name that exists and one that does not.
  if (const auto wait = guard_->refusal(c.user, s.source, t_s)) {
    // Tenths of a second, rounded up (a hair of float error is not a tenth).
    const double in_s = std::ceil(wait->retry_in_s * 10 - 1e-6) / 10;
    ko(s, id, rcp::code::kBackoff, wait->why + "; retry in " + number(in_s) + " s");
    return;
  }
  // An unknown user is checked against a decoy hash, a user who may not use the profile
  // against the user's own: the reply and its time cannot tell them from a wrong password.
  Verifier::Job job{
      s.id, id, {}, c.password, c.user, s.source, profile->second == ProfileRole::Observer, false};
  if (auto user = users.users.find(c.user); user != users.users.end()) {
    job.hash = user->second.hash;
    job.allowed = std::find(user->second.profiles.begin(), user->second.profiles.end(),
                            c.profile) != user->second.profiles.end();
  }
  const RcpServing& lim = options_.serving;
  switch (verifier_->submit(std::move(job))) {
    case Verifier::Taken::Queued:
      s.authenticating = true;
      return;
    case Verifier::Taken::SourceBusy:
      ko(s, id, rcp::code::kServiceUnavailable,
         std::to_string(lim.logins_per_source) + " logins from " + s.source +
             " are being checked (logins_per_source); retry when one is answered");
      return;
    case Verifier::Taken::Busy:
      ko(s, id, rcp::code::kServiceUnavailable,
         std::to_string(lim.pending_logins) +
             " logins are being checked (pending_logins); retry in a moment");
      return;
  }
}

void CommandServer::connected(Session& s, std::uint64_t id, const std::string& name,
                              bool observer) {
  const RcpServing& lim = options_.serving;
  if (observer) {
    // The last reserved_sessions slots are for operators: observers may not fill them.
    std::size_t observers = 0;
    for (const auto& [sid, o] : sessions_) {
      observers += o.connected && o.observer && !o.lost && !o.finished;
    }
    if (observers + lim.reserved_sessions >= lim.max_sessions) {
      ko(s, id, rcp::code::kServiceUnavailable,
         "the server is full: its last " + std::to_string(lim.reserved_sessions) + " of " +
             std::to_string(lim.max_sessions) +
             " connections are kept for operators (reserved_sessions); closing");
      s.finished = s.closed = true;
      return;
    }
  }
  s.connected = true;
  // Idle from now: a slow password check is not the session's silence.
  s.last_line_s = std::max(s.last_line_s, last_tick_s_);
  s.observer = observer;
  s.name = name;
  auto& account = accounts_[name];
  bool resumed = false;
  if (account && !account->live) {
    // The previous connection of this user was lost: continue its ids and its control.
    resumed = true;
    s.next_id = std::max(s.next_id, account->last_id + 1);
  } else if (!account || account->live) {
    account = std::make_shared<Account>();
  }
  account->live = true;
  s.account = account;
  ok(s, id, rcp::Progress::Completed);
  if (!resumed) return;
  send_to(s, rcp::NotifyState{"SESSION", "resumed " + std::to_string(account->last_id)});
  // A lost controller that comes back within the watchdog keeps control and its motions.
  const Session* holder = find(controller_);
  if (holder && holder->lost && holder->name == name && !observer) {
    const SessionId old = controller_;
    controller_ = s.id;
    lost_deadline_s_ = -1;
    for (auto& r : queue_) {
      if (r.session == old) r.session = s.id;
    }
    for (auto& c : choices_) {
      if (c.session == old) c.session = s.id;
    }
    sessions_.erase(old);
    send_to(s, rcp::NotifyState{"CONTROL", name});
  }
}

void CommandServer::control_begin(Session& s, std::uint64_t id) {
  if (s.observer) {
    ko(s, id, rcp::code::kNoControl, "profile of " + s.name + " observes; it may not take control");
    return;
  }
  if (controller_ == s.id) {
    ok(s, id, rcp::Progress::Completed);
    return;
  }
  if (local_control_ || controller_ != 0) {
    ko(s, id, rcp::code::kControlHeld, "control is held by " + holder_name());
    return;
  }
  controller_ = s.id;
  ok(s, id, rcp::Progress::Completed);
  notify_others(s.id, "CONTROL", s.name);
}

void CommandServer::release_control(SessionId from, double t_s) {
  (void)t_s;
  if (controller_ != from) return;
  controller_ = 0;
  lost_deadline_s_ = -1;
  notify_others(from, "CONTROL", "none");
}

bool CommandServer::may_move(Session& s, std::uint64_t id, const std::string& what) {
  if (s.observer) {
    ko(s, id, rcp::code::kNoControl, s.name + " observes; observers may not " + what);
    return false;
  }
  if (controller_ == s.id) return true;
  if (local_control_ || controller_ != 0) {
    ko(s, id, rcp::code::kControlHeld, "control is held by " + holder_name());
  } else {
    ko(s, id, rcp::code::kNoControl, "send CONTROL BEGIN before " + what);
  }
  return false;
}

void CommandServer::link_lost(SessionId session, double t_s) {
  Session* s = find(session);
  if (!s || s->lost) return;
  s->lost = true;
  s->send = nullptr;
  if (s->authenticating && verifier_) verifier_->cancel(session);
  s->held.clear();
  if (s->account) s->account->live = false;
  if (controller_ == session && !s->finished) {
    lost_deadline_s_ = t_s + options_.serving.watchdog_s.value;
    notify_others(session, "CONTROL", s->name + " (link lost)");
    return;  // kept until the watchdog fires or the user comes back
  }
  choices_.erase(std::remove_if(choices_.begin(), choices_.end(),
                                [session](const Choice& c) { return c.session == session; }),
                 choices_.end());
  sessions_.erase(session);
}

void CommandServer::take_local_control(double t_s) {
  (void)t_s;
  cancel_all(rcp::code::kBusy, "control taken back by the local console");
  local_control_ = true;
  const SessionId old = controller_;
  controller_ = 0;
  lost_deadline_s_ = -1;
  if (Session* h = find(old); h && h->lost) sessions_.erase(old);
  notify_others(0, "CONTROL", "local");
}

void CommandServer::release_local_control(double t_s) {
  (void)t_s;
  if (!local_control_) return;
  local_control_ = false;
  notify_others(0, "CONTROL", "none");
}

bool CommandServer::settle_logins(std::chrono::milliseconds limit) {
  return !verifier_ || verifier_->wait_idle(limit);
}

void CommandServer::tick_logins(double t_s) {
  // Logins whose password check has finished; then the lines they held, in order.
  if (verifier_) {
    for (auto& r : verifier_->take()) {
      // A failure counts even when its connection has gone: closing does not dodge backoff.
      if (r.ok) {
        guard_->succeeded(r.job.name, r.job.source, t_s);
      } else {
        guard_->failed(r.job.name, r.job.source, t_s);
      }
      Session* s = find(r.job.session);
      if (!s || s->lost) continue;
      s->authenticating = false;
      if (r.ok) {
        connected(*s, r.job.id, r.job.name, r.job.observer);
      } else {
        ko(*s, r.job.id, rcp::code::kRefused, "bad user, password or profile");
      }
      release_held(*s, t_s);
    }
  }
}

void CommandServer::release_held(Session& s, double t_s) {
  while (!s.held.empty() && !s.authenticating && !s.lost && !s.closed) {
    const std::string line = std::move(s.held.front());
    s.held.pop_front();
    handle(s, line, t_s);
  }
  if (s.authenticating || s.lost || s.closed) return;  // a held CONNECT: the rest waits
  for (; s.overflow > 0; --s.overflow) {
    ko(s, s.next_id++, rcp::code::kServiceUnavailable,
       "line not taken: " + std::to_string(options_.serving.held_lines) +
           " lines were already waiting for the login check (held_lines)");
  }
}

}  // namespace rhr::core
