#include "rhr/core/roles/users.hpp"

#include <sodium.h>
#include <yaml-cpp/yaml.h>

#include <stdexcept>

#include "rhr/sdk/paths.hpp"

namespace rhr::core {

namespace {

void init_sodium() {
  // sodium_init is idempotent and thread-safe; < 0 only when no entropy source exists.
  if (sodium_init() < 0) throw std::runtime_error("libsodium could not be initialised");
}

}  // namespace

std::string hash_password(std::string_view password, HashCost cost) {
  init_sodium();
  char out[crypto_pwhash_STRBYTES];
  const bool minimal = cost == HashCost::Minimal;
  if (crypto_pwhash_str(
          out, password.data(), password.size(),
          minimal ? crypto_pwhash_OPSLIMIT_MIN : crypto_pwhash_OPSLIMIT_INTERACTIVE,
          minimal ? crypto_pwhash_MEMLIMIT_MIN : crypto_pwhash_MEMLIMIT_INTERACTIVE) != 0) {
    throw std::runtime_error("crypto_pwhash_str failed (out of memory?)");
  }
  return std::string(out);
}

bool verify_password(const std::string& hash, std::string_view password) {
  init_sodium();
  if (hash.empty() || hash.size() >= crypto_pwhash_STRBYTES) return false;
  return crypto_pwhash_str_verify(hash.c_str(), password.data(), password.size()) == 0;
}

UserDirectory UserDirectory::load(const std::filesystem::path& file) {
  const std::string where = file.string();
  // A FIFO or a device named as the users file is refused here, not waited on.
  const std::string text = sdk::read_data_file(file, kMaxUsersFileBytes);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
  if (!root.IsMap()) throw std::runtime_error(where + ": expected a map with profiles and users");
  UserDirectory d;
  try {
    for (const auto& p : root["profiles"]) {
      const std::string name = p.first.as<std::string>();
      const std::string role = p.second.as<std::string>();
      if (role != "operator" && role != "observer") {
        throw std::runtime_error("profiles." + name + ": role must be operator or observer, not '" +
                                 role + "'");
      }
      d.profiles[name] = role == "operator" ? ProfileRole::Operator : ProfileRole::Observer;
    }
    for (const auto& u : root["users"]) {
      UserEntry e;
      e.name = u.first.as<std::string>();
      const std::string at = "users." + e.name;
      if (!u.second.IsMap() || !u.second["hash"]) throw std::runtime_error(at + ": needs a hash");
      e.hash = u.second["hash"].as<std::string>();
      if (e.hash.rfind("$argon2", 0) != 0 || e.hash.size() >= crypto_pwhash_STRBYTES) {
        throw std::runtime_error(at +
                                 ".hash: not a crypto_pwhash_str line (make one with "
                                 "`rhr user hash`)");
      }
      for (const auto& p : u.second["profiles"]) {
        const std::string profile = p.as<std::string>();
        if (!d.profiles.count(profile)) {
          throw std::runtime_error(at + ".profiles: no profile '" + profile + "'");
        }
        e.profiles.push_back(profile);
      }
      if (e.profiles.empty()) throw std::runtime_error(at + ": needs at least one profile");
      d.users[e.name] = std::move(e);
    }
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(where + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
  if (d.users.empty()) throw std::runtime_error(where + ": no users");
  return d;
}

}  // namespace rhr::core
