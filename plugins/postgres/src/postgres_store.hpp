#pragma once
// The postgres store component. Its members are defined by seam: configuration, schema
// and transactions in postgres_store.cpp; objects, skills, behaviours and
// acknowledgements in postgres_records.cpp; events and notifications in
// postgres_notifications.cpp.

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "postgres_connection.hpp"
#include "rhr/sdk/store.hpp"
#include "rhr/sdk/store_support.hpp"

namespace rhr::plugins::postgres_store {

class PostgresStore : public sdk::Store {
 public:
  using Clock = std::chrono::steady_clock;

  static std::vector<sdk::ParamSpec> parameters();

  ~PostgresStore() override = default;

  void configure(const sdk::ComponentContext& context, const sdk::Params& params) override;
  void stop() noexcept override;

  void put_object(const sdk::ObjectRecord& object) override;
  std::optional<sdk::ObjectRecord> get_object(const std::string& id) const override;
  std::vector<sdk::ObjectRecord> find_objects(
      const std::map<std::string, std::string>& attributes) const override;
  bool remove_object(const std::string& id) override;

  std::int64_t upload_skill(const std::string& object_id, const std::string& task,
                            const std::string& document,
                            const sdk::Provenance& provenance) override;
  void restore_skill(const sdk::SkillRecord& record) override;
  std::optional<sdk::SkillRecord> download_skill(
      const std::string& object_id, const std::string& task,
      std::optional<std::int64_t> version) const override;
  std::vector<std::int64_t> skill_versions(const std::string& object_id,
                                           const std::string& task) const override;
  std::vector<sdk::SkillRecord> list_skills(const std::string& object_id) const override;

  void put_behaviour(const sdk::Behaviour& behaviour) override;
  std::optional<sdk::Behaviour> get_behaviour(const std::string& name) const override;
  bool remove_behaviour(const std::string& name) override;
  std::vector<sdk::Behaviour> list_behaviours() const override;

  std::vector<sdk::StoreEvent> events_since(std::int64_t after) const override;
  int subscribe(std::function<void(const sdk::StoreEvent&)> callback) override;
  void unsubscribe(int subscription) override;
  std::size_t poll_notifications() override;

  void acknowledge(const sdk::Acknowledgement& ack) override;
  std::vector<sdk::Acknowledgement> acknowledgements(const std::string& object_id,
                                                     const std::string& task) const override;

  void import_contents(const sdk::StoreContents& contents) override;
  sdk::StoreDamage find_damage() const override;

  std::int64_t request_skill(const sdk::SkillRequest& request) override;
  std::vector<sdk::SkillRequest> skill_requests(bool open_only) const override;
  std::int64_t serve_request(std::int64_t request_id, const std::string& document,
                             const sdk::Provenance& provenance) override;

 private:
  // In a write: assigns the next version of the record's skill and stores it (log_event
  // follows).
  void write_upload(sdk::SkillRecord& record);
  // Runs `body` in a transaction, again when the server reports a deadlock or a
  // serialisation failure (nothing of the failed attempt is kept).
  template <class F>
  auto write(F&& body) -> decltype(body()) {
    for (int attempt = 1;; ++attempt) {
      db_.ensure();
      db_.simple("BEGIN", "starting a write");
      try {
        auto result = body();
        db_.simple("COMMIT", "committing");
        return result;
      } catch (const PgError& e) {
        rollback();
        if (!e.retryable() || attempt >= 8) throw;
        log().debug("{}: retrying after {}", where_, e.what());
        std::this_thread::sleep_for(std::chrono::milliseconds(2 * attempt));
      } catch (...) {
        rollback();
        throw;
      }
    }
  }

  void rollback() noexcept;

  // Creates or upgrades the schema under an advisory lock, so processes that start
  // together do not race; refuses tables that are not an rhr store, or a newer schema.
  void migrate();

  // In a write: refuses a skill of an unknown object, and keeps the object until commit.
  void require_object(const std::string& object_id, const std::string& task);
  // The writes of one call each, inside the caller's write().
  void write_object(const sdk::ObjectRecord& object);
  // Refuses a version not above the skill's head, then moves the head and inserts it.
  void write_restored(const sdk::SkillRecord& record);
  void write_acknowledgement(const sdk::Acknowledgement& ack);
  void write_behaviour(const sdk::Behaviour& behaviour);
  // In a write: the version's row and its figures.
  void insert_version(const sdk::SkillRecord& r);
  // In a write, as its last statements: the version's event (with its NOTIFY). The event
  // counter stays locked until the commit, so sequences become visible in order.
  void log_event(const sdk::SkillRecord& r);

  void start_listening();
  // Reads what NOTIFYs arrived; true if any did, or if the listening connection had to be
  // re-established (anything may have been missed meanwhile).
  bool drain_notifications();
  std::vector<sdk::StoreEvent> read_events(std::int64_t after) const;
  std::int64_t max_sequence() const;

  // Guards both connections and what poll_notifications() last did: a store may be called
  // from several threads (the subscribers guard themselves).
  mutable std::mutex mutex_;
  mutable Connection db_;
  Connection listen_;
  std::string url_, schema_, channel_;
  std::string where_ = "postgres:(not configured)";
  int connect_timeout_s_ = 5;
  sdk::DocumentPolicy documents_;
  std::chrono::milliseconds catchup_interval_{1000};
  Clock::time_point last_catchup_{};
  sdk::StoreSubscribers subscribers_;
  bool wrote_ = false;
};

}  // namespace rhr::plugins::postgres_store
