#pragma once
/// @file
/// Users and profiles of a robot's command server (seed §6.2.1: "a connection negotiation
/// according to predefined users and protocols"). Passwords are kept only as libsodium
/// `crypto_pwhash_str` lines (Argon2id, salted); nothing else about a password is stored.

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace rhr::core {

/// What a profile may do: an operator may take control and move the robot; an observer
/// may only connect and query.
enum class ProfileRole { Operator, Observer };

struct UserEntry {
  std::string name;
  std::string hash;                   ///< a crypto_pwhash_str line ("$argon2id$...")
  std::vector<std::string> profiles;  ///< the profiles this user may connect with
};

/// Largest users file accepted (a few hundred bytes per user).
inline constexpr std::uintmax_t kMaxUsersFileBytes = 1u << 20;

/// The users file a robot role names (`serves: { rcp: LINK, users: FILE }`):
///
///     profiles: { operator: operator, observer: observer }   # profile: role
///     users:
///       alice: { hash: "$argon2id$...", profiles: [operator, observer] }
struct UserDirectory {
  std::map<std::string, ProfileRole> profiles;
  std::map<std::string, UserEntry> users;

  /// Reads and checks a users file; throws std::runtime_error naming the file and the entry
  /// (sdk::DataFileError for a file that is missing, not a regular file, such as a FIFO, or
  /// larger than kMaxUsersFileBytes).
  static UserDirectory load(const std::filesystem::path& file);
};

/// Cost of a new hash: Interactive is libsodium's interactive limits (for people);
/// Minimal its smallest, for tests only.
enum class HashCost { Interactive, Minimal };

/// A salted Argon2id hash line for `password`; throws std::runtime_error when libsodium
/// cannot be initialised or runs out of memory.
std::string hash_password(std::string_view password, HashCost cost = HashCost::Interactive);
/// True when `password` matches `hash` (constant time in the password); false for any
/// malformed hash.
bool verify_password(const std::string& hash, std::string_view password);
/// A hash of a random password with the Argon2 parameters (algorithm, memory, passes) that
/// most of the directory's hashes have: checking a password against it costs what checking
/// a user's hash costs, so a login for an unknown user takes as long as a wrong password.
/// Throws std::runtime_error when libsodium cannot make it (out of memory).
std::string decoy_hash(const UserDirectory& users);

}  // namespace rhr::core
