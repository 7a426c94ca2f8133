// The inproc transport beyond its contract: capacities from parameters, separate address
// spaces per instance. Its source is linked in statically (RHR_STATIC_COMPONENTS).
#include <gtest/gtest.h>

#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/transport.hpp"

using namespace std::chrono_literals;

namespace {

rhr::core::ComponentHandle make(const rhr::core::PluginLoader& loader, rhr::sdk::Params p) {
  auto h = loader.create("inproc", rhr::sdk::Kind::Transport);
  p.apply_defaults(h.info().parameters);
  h->configure({}, p);
  return h;
}

}  // namespace

TEST(InprocTransport, CapacityInMessagesAndBytesBoundsTheQueue) {
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  rhr::sdk::Params p;
  p.set("capacity_messages", std::int64_t{3});
  p.set("capacity_bytes", std::int64_t{10});
  auto h = make(loader, p);
  auto* t = h.as<rhr::sdk::Transport>();
  auto listener = t->listen("x");
  auto client = t->connect("x", 100ms);
  auto server = listener->accept(100ms);
  ASSERT_TRUE(server);
  EXPECT_EQ(client->send("1234"), rhr::sdk::SendStatus::Sent);
  EXPECT_EQ(client->send("12345"), rhr::sdk::SendStatus::Sent);
  EXPECT_EQ(client->send("12"), rhr::sdk::SendStatus::Full) << "11 bytes > 10";
  EXPECT_EQ(client->send("1"), rhr::sdk::SendStatus::Sent);
  EXPECT_EQ(client->send(""), rhr::sdk::SendStatus::Full) << "4 messages > 3";
  EXPECT_EQ(server->receive(0ms).message, "1234");
  EXPECT_EQ(client->send(""), rhr::sdk::SendStatus::Sent);
  EXPECT_EQ(listener->address(), "inproc:x");
}

TEST(InprocTransport, EachInstanceHasItsOwnAddresses) {
  rhr::core::PluginLoader loader{rhr::core::PluginCatalog::discover({})};
  auto a = make(loader, {});
  auto b = make(loader, {});
  auto la = a.as<rhr::sdk::Transport>()->listen("earth_moon");
  EXPECT_NO_THROW(b.as<rhr::sdk::Transport>()->listen("earth_moon"));
  EXPECT_THROW(b.as<rhr::sdk::Transport>()->connect("mars", 10ms), rhr::sdk::TransportError);
  EXPECT_THROW(a.as<rhr::sdk::Transport>()->listen(""), rhr::sdk::TransportError);
  la->close();
  EXPECT_NO_THROW(a.as<rhr::sdk::Transport>()->listen("earth_moon")) << "closing frees it";
}
