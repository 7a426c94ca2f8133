#include "rhr/core/roles/users.hpp"

#include <sodium.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <map>
#include <optional>
#include <stdexcept>
#include <tuple>

#include "rhr/sdk/input_limits.hpp"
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

namespace {

// The parameters of a crypto_pwhash_str line: "$argon2id$v=19$m=65536,t=2,p=1$salt$hash".
struct HashParameters {
  int alg;
  unsigned long long memory_kib;
  unsigned long long passes;
};

std::optional<HashParameters> parameters_of(const std::string& hash) {
  HashParameters p{};
  std::string rest;
  if (hash.rfind("$argon2id$", 0) == 0) {
    p.alg = crypto_pwhash_ALG_ARGON2ID13;
    rest = hash.substr(10);
  } else if (hash.rfind("$argon2i$", 0) == 0) {
    p.alg = crypto_pwhash_ALG_ARGON2I13;
    rest = hash.substr(9);
  } else {
    return std::nullopt;
  }
  unsigned version = 0, lanes = 0;
  if (std::sscanf(rest.c_str(), "v=%u$m=%llu,t=%llu,p=%u$", &version, &p.memory_kib, &p.passes,
                  &lanes) != 4) {
    return std::nullopt;
  }
  return p;
}

}  // namespace

std::string decoy_hash(const UserDirectory& users) {
  init_sodium();
  // The most common parameters; ties go to the costlier, so a decoy never answers faster.
  std::map<std::tuple<unsigned long long, unsigned long long, int>, int> seen;
  for (const auto& [name, user] : users.users) {
    if (auto p = parameters_of(user.hash)) ++seen[{p->memory_kib, p->passes, p->alg}];
  }
  HashParameters use{crypto_pwhash_ALG_ARGON2ID13, crypto_pwhash_MEMLIMIT_INTERACTIVE / 1024,
                     crypto_pwhash_OPSLIMIT_INTERACTIVE};
  int best = 0;
  for (const auto& [key, n] : seen) {
    if (n < best) continue;
    best = n;
    use = {std::get<2>(key), std::get<0>(key), std::get<1>(key)};
  }
  unsigned char secret[32];
  randombytes_buf(secret, sizeof secret);
  char out[crypto_pwhash_STRBYTES];
  const int rc =
      crypto_pwhash_str_alg(out, reinterpret_cast<const char*>(secret), sizeof secret, use.passes,
                            static_cast<std::size_t>(use.memory_kib) * 1024, use.alg);
  sodium_memzero(secret, sizeof secret);
  if (rc != 0) throw std::runtime_error("crypto_pwhash_str_alg failed (out of memory?)");
  return std::string(out);
}

UserDirectory UserDirectory::load(const std::filesystem::path& file) {
  const std::string where = file.string();
  // A FIFO or a device named as the users file is refused here, not waited on.
  const std::string text = sdk::read_data_file(file, kMaxUsersFileBytes);
  if (const auto problem = sdk::check_yaml_nesting(text)) {
    throw std::runtime_error(problem->str(where));
  }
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
