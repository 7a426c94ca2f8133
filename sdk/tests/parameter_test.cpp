#include <gtest/gtest.h>

#include <cmath>

#include "rhr/sdk/parameter.hpp"

using rhr::sdk::Params;
using rhr::sdk::ParamSpec;
using rhr::sdk::ParamType;
using rhr::sdk::ParamValue;

TEST(ParamSpec, ChecksTypeRangeChoicesAndSize) {
  auto rate = ParamSpec::real("rate_hz", 100).range(1, 1000);
  EXPECT_EQ(rate.check(ParamValue{50.0}), "");
  EXPECT_EQ(rate.check(ParamValue{std::int64_t{50}}), "");  // integer literal accepted
  EXPECT_EQ(rate.check(ParamValue{2000.0}), "value 2000 is outside [1, 1000]");
  EXPECT_EQ(rate.check(ParamValue{std::nan("")}), "value nan is not finite");
  EXPECT_EQ(rate.check(ParamValue{std::string("fast")}), "expected a number");

  auto mode = ParamSpec::choice("mode", {"seds", "gmr"}, "seds");
  EXPECT_EQ(mode.check(ParamValue{std::string("gmr")}), "");
  EXPECT_EQ(mode.check(ParamValue{std::string("svm")}), "'svm' is not one of: seds, gmr");

  auto gravity = ParamSpec::vector("gravity", {0, 0, -9.81}).length(3);
  EXPECT_EQ(gravity.check(ParamValue{std::vector<double>{0, 0, -1.62}}), "");
  EXPECT_EQ(gravity.check(ParamValue{std::vector<double>{0, -1.62}}), "expected 3 numbers, got 2");

  auto k = ParamSpec::integer("k", 6).range(1, 64);
  EXPECT_EQ(k.check(ParamValue{2.5}), "expected an int");
  EXPECT_EQ(k.check(ParamValue{std::int64_t{0}}), "value 0 is outside [1, 64]");

  auto flag = ParamSpec::boolean("passive", false);
  EXPECT_EQ(flag.check(ParamValue{std::int64_t{1}}), "expected a bool");

  auto script = ParamSpec::texts("script", {});
  EXPECT_EQ(script.check(ParamValue{std::vector<std::string>{"CONNECT a"}}), "");
  EXPECT_EQ(script.check(ParamValue{std::string("CONNECT a")}), "expected a list of strings");
}

TEST(ParamSpec, RequiredHasNoDefault) {
  auto p = ParamSpec::required("path", ParamType::String);
  EXPECT_FALSE(p.default_value.has_value());
  EXPECT_EQ(p.type, ParamType::String);
}

TEST(Params, DefaultsFillAndIntegersWidenForDoubles) {
  std::vector<ParamSpec> specs = {ParamSpec::real("dt", 0.001), ParamSpec::integer("k", 6),
                                  ParamSpec::text("name", "x")};
  Params p;
  p.set("dt", std::int64_t{1});
  p.apply_defaults(specs);
  EXPECT_DOUBLE_EQ(p.get_double("dt"), 1.0);
  EXPECT_TRUE(std::holds_alternative<double>(p.value("dt")));
  EXPECT_EQ(p.get_int("k"), 6);
  EXPECT_EQ(p.get_string("name"), "x");
  EXPECT_THROW(p.get_int("name"), rhr::sdk::ParamError);
  EXPECT_THROW(p.get_string("missing"), rhr::sdk::ParamError);
}

TEST(ParamValue, RendersLikeYaml) {
  EXPECT_EQ(rhr::sdk::to_string(ParamValue{true}), "true");
  EXPECT_EQ(rhr::sdk::to_string(ParamValue{std::vector<double>{0, -1.62}}), "[0, -1.62]");
  EXPECT_EQ(rhr::sdk::to_string(ParamValue{std::vector<std::string>{"a", "b"}}), "[\"a\", \"b\"]");
}
