// The plugin loader against deliberately broken plugins: each break gives its own typed
// error with a message that names the plugin, where the runtime looked and what it found.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <set>

#include "rhr/core/plugin/abi.hpp"
#include "rhr/core/plugin/loader.hpp"
#include "rhr/sdk/console.hpp"
#include "rhr/sdk/plant.hpp"
#include "rhr/sdk/plugin.hpp"

namespace fs = std::filesystem;
using rhr::core::LoadError;
using rhr::core::LoadErrorCode;
using rhr::core::PluginCatalog;
using rhr::core::PluginLoader;
using rhr::core::SearchPath;

namespace {

PluginLoader fixture_loader() {
  SearchPath p;
  p.add(RHR_TEST_FIXTURE_DIR, "fixtures");
  return PluginLoader(PluginCatalog::discover(p));
}

LoadError expect_load_error(const PluginLoader& loader, const std::string& name,
                            std::optional<rhr::sdk::Kind> kind = std::nullopt) {
  try {
    loader.create(name, kind);
  } catch (const LoadError& e) {
    return e;
  }
  ADD_FAILURE() << "loading '" << name << "' did not fail";
  return LoadError(LoadErrorCode::NotFound, name, "unexpected success");
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

TEST(Loader, LoadsAGoodComponentAndKeepsItsLibraryAlive) {
  auto loader = fixture_loader();
  rhr::core::ComponentHandle h = loader.create("fx_good", rhr::sdk::Kind::Console);
  ASSERT_TRUE(h);
  EXPECT_EQ(h.info().name, "fx_good");
  EXPECT_EQ(h.info().kind, rhr::sdk::Kind::Console);
  EXPECT_EQ(h.info().plugin_version, "1.0.0");
  auto* console = h.as<rhr::sdk::Console>();
  ASSERT_NE(console, nullptr);
  EXPECT_TRUE(console->outgoing(0).empty());
  EXPECT_EQ(h.as<rhr::sdk::Plant>(), nullptr);
}

TEST(Loader, ValidateHookIsHandedOutOnlyWhenTheDescriptorHasIt) {
  auto loader = fixture_loader();
  EXPECT_EQ(loader.describe("fx_good").validate, nullptr);
  const auto validating = loader.describe("fx_validating");
  ASSERT_NE(validating.validate, nullptr);
  rhr::sdk::ValidationContext v;
  validating.validate(rhr::sdk::Params{}, v);
  ASSERT_EQ(v.problems().size(), 1u);
  EXPECT_EQ(v.problems()[0].message, "fixture validate() was called");
  // An SDK 1.0 descriptor is shorter: it still loads, and the field past its end is not read.
  const auto old = loader.describe("fx_sdk10");
  EXPECT_EQ(old.sdk_version.str(), "1.0");
  EXPECT_EQ(old.validate, nullptr);
  EXPECT_TRUE(loader.create("fx_sdk10"));
}

TEST(Loader, NotFoundListsSearchPathAndSuggestsNearName) {
  auto loader = fixture_loader();
  LoadError e = expect_load_error(loader, "fx_goood");
  EXPECT_EQ(e.code(), LoadErrorCode::NotFound);
  EXPECT_TRUE(contains(e.what(), "did you mean 'fx_good'?")) << e.what();
  EXPECT_TRUE(contains(e.what(), RHR_TEST_FIXTURE_DIR)) << e.what();
  EXPECT_TRUE(contains(e.what(), "fixtures")) << e.what();
  ASSERT_EQ(e.searched().size(), 1u);
}

TEST(Loader, NoFactorySymbol) {
  LoadError e = expect_load_error(fixture_loader(), "fx_no_factory");
  EXPECT_EQ(e.code(), LoadErrorCode::NoFactory);
  EXPECT_TRUE(contains(e.what(), "rhr_factory_fx_no_factory")) << e.what();
  EXPECT_TRUE(contains(e.what(), "libfx_no_factory.so")) << e.what();
}

TEST(Loader, InterfaceMajorVersionMismatch) {
  LoadError e = expect_load_error(fixture_loader(), "fx_interface_major");
  EXPECT_EQ(e.code(), LoadErrorCode::InterfaceMismatch);
  EXPECT_TRUE(contains(e.what(), "rhr.console 99.0")) << e.what();
  EXPECT_TRUE(contains(
      e.what(), "this runtime provides rhr.console " + rhr::sdk::Console::interface_version.str()))
      << e.what();
}

TEST(Loader, APerceptionPluginOfInterfaceOneIsRefused) {
  // Perception 2.0 replaced 1.0's frame and detections: a 1.x plugin's vtable is not ours.
  LoadError e = expect_load_error(fixture_loader(), "fx_perception_1");
  EXPECT_EQ(e.code(), LoadErrorCode::InterfaceMismatch);
  EXPECT_TRUE(contains(e.what(), "implements rhr.perception 1.0")) << e.what();
  EXPECT_TRUE(contains(e.what(), "this runtime provides rhr.perception 2.0")) << e.what();
  EXPECT_TRUE(contains(e.what(), "libfx_perception_1.so")) << e.what();
}

TEST(Loader, LocomotionOneIsRefusedByLocomotionTwo) {
  // Locomotion 2.0 changed update() and added state() and failure(): a 1.x plugin's
  // vtable does not match, so it is refused before anything is created.
  LoadError e = expect_load_error(fixture_loader(), "fx_locomotion_v1");
  EXPECT_EQ(e.code(), LoadErrorCode::InterfaceMismatch);
  EXPECT_TRUE(contains(e.what(), "implements rhr.locomotion 1.0")) << e.what();
  EXPECT_TRUE(contains(e.what(), "rhr.locomotion 2.0")) << e.what();
}

TEST(Loader, ManipulationOneIsRefusedByManipulationTwo) {
  // Manipulation 2.0 changed update() and added frames, queries and failure(): a 1.x
  // plugin's vtable does not match, so it is refused before anything is created.
  LoadError e = expect_load_error(fixture_loader(), "fx_manipulation_v1");
  EXPECT_EQ(e.code(), LoadErrorCode::InterfaceMismatch);
  EXPECT_TRUE(contains(e.what(), "implements rhr.manipulation 1.0")) << e.what();
  EXPECT_TRUE(contains(e.what(), "rhr.manipulation 2.0")) << e.what();
}

TEST(Loader, SdkVersionMismatch) {
  LoadError e = expect_load_error(fixture_loader(), "fx_sdk_major");
  EXPECT_EQ(e.code(), LoadErrorCode::SdkVersionMismatch);
  EXPECT_TRUE(contains(e.what(), "SDK 0.")) << e.what();
}

TEST(Loader, AbiTagMismatch) {
  LoadError e = expect_load_error(fixture_loader(), "fx_abi");
  EXPECT_EQ(e.code(), LoadErrorCode::AbiMismatch);
  EXPECT_TRUE(contains(e.what(), "msvc143-debug")) << e.what();
  EXPECT_TRUE(contains(e.what(), rhr::core::runtime_abi_tag())) << e.what();
}

TEST(Loader, AnotherOpenCvMajorIsRefusedNamingBothTags) {
  LoadError e = expect_load_error(fixture_loader(), "fx_abi_opencv");
  EXPECT_EQ(e.code(), LoadErrorCode::AbiMismatch);
  EXPECT_TRUE(contains(e.what(), std::string("built with ABI '") + RHR_ABI_TAG "-opencv99'"))
      << e.what();
  EXPECT_TRUE(contains(e.what(), std::string("this runtime has '") + rhr::core::runtime_abi_tag()))
      << e.what();
  EXPECT_TRUE(contains(e.what(), "opencv99 against opencv" RHR_DETAIL_STR(CV_VERSION_MAJOR)))
      << e.what();
  EXPECT_TRUE(contains(e.what(), "libfx_abi_opencv.so")) << e.what();
}

TEST(Loader, AKindThatPassesImagesMustCarryTheOpenCvPart) {
  // A console passes cv::Mat: a tag without OpenCV's major version cannot be trusted.
  LoadError e = expect_load_error(fixture_loader(), "fx_abi_imageless");
  EXPECT_EQ(e.code(), LoadErrorCode::AbiMismatch);
  EXPECT_TRUE(contains(e.what(), "a console passes images")) << e.what();
  EXPECT_TRUE(contains(e.what(), std::string("built with ABI '") + RHR_ABI_TAG "'")) << e.what();
}

TEST(Loader, AStoreWithoutTheOpenCvPartIsAccepted) {
  auto loader = fixture_loader();
  const rhr::core::ComponentInfo info = loader.describe("fx_store_imageless");
  EXPECT_EQ(info.kind, rhr::sdk::Kind::Store);
  EXPECT_EQ(info.abi_tag, RHR_ABI_TAG);
  EXPECT_EQ(info.abi_tag.find("opencv"), std::string::npos) << info.abi_tag;
}

TEST(Abi, TheRuntimeTagCarriesOpenCvsMajorVersion) {
  EXPECT_EQ(std::string(rhr::core::runtime_abi_tag()),
            RHR_ABI_TAG "-opencv" RHR_DETAIL_STR(CV_VERSION_MAJOR));
  EXPECT_EQ(std::string(RHR_ABI_TAG).find("opencv"), std::string::npos);
}

TEST(Abi, TheOpenCvPartIsComparedOnlyWhenBothTagsHaveIt) {
  using rhr::core::abi_mismatch;
  using rhr::sdk::Kind;
  const std::string base = RHR_ABI_TAG;
  const std::string runtime = base + "-opencv4";
  // Image-free kinds: with or without the part, as long as a part they have agrees.
  for (Kind k : {Kind::Store, Kind::Transport, Kind::Learner}) {
    EXPECT_EQ(abi_mismatch(k, base, runtime), "") << rhr::sdk::to_string(k);
    EXPECT_EQ(abi_mismatch(k, runtime, runtime), "") << rhr::sdk::to_string(k);
    EXPECT_NE(abi_mismatch(k, base + "-opencv5", runtime), "") << rhr::sdk::to_string(k);
    EXPECT_EQ(abi_mismatch(k, base + "-opencv5", base), "") << rhr::sdk::to_string(k);
  }
  // Image kinds: the part is required and must agree.
  for (Kind k : {Kind::Plant, Kind::Perception, Kind::Console, Kind::Demonstrator, Kind::Locomotion,
                 Kind::Manipulation}) {
    EXPECT_EQ(abi_mismatch(k, runtime, runtime), "") << rhr::sdk::to_string(k);
    EXPECT_NE(abi_mismatch(k, base, runtime), "") << rhr::sdk::to_string(k);
    EXPECT_NE(abi_mismatch(k, base + "-opencv5", runtime), "") << rhr::sdk::to_string(k);
  }
  // The common part must always agree, and the message gives both tags whole.
  const std::string other = "libstdc++12-cxx11abi0-eigen3.4-align16";
  EXPECT_EQ(abi_mismatch(Kind::Store, other, runtime),
            "built with ABI '" + other + "'; this runtime has '" + runtime + "'");
  EXPECT_EQ(abi_mismatch(Kind::Plant, base + "-opencv5", runtime),
            "built with ABI '" + base + "-opencv5'; this runtime has '" + runtime +
                "' (opencv5 against opencv4: cv::Mat differs between OpenCV's major versions)");
}

TEST(Loader, ConstructorThatThrows) {
  LoadError e = expect_load_error(fixture_loader(), "fx_ctor_throws");
  EXPECT_EQ(e.code(), LoadErrorCode::ConstructorThrew);
  EXPECT_TRUE(contains(e.what(), "fixture camera is not connected")) << e.what();
}

TEST(Loader, UnresolvedSymbolCarriesTheDynamicLoadersMessage) {
  LoadError e = expect_load_error(fixture_loader(), "fx_unresolved");
  EXPECT_EQ(e.code(), LoadErrorCode::UnresolvedSymbol);
  EXPECT_TRUE(contains(e.loader_message(), "rhr_fixture_symbol_nobody_defines"))
      << e.loader_message();
  EXPECT_TRUE(contains(e.what(), "loader said:")) << e.what();
  // The one-line reason (what `rhr validate` prints) names the symbol too, and nothing of
  // an unrelated errno or a stray parenthesis follows dlerror's text.
  EXPECT_EQ(e.reason(),
            "the dynamic loader could not open the library (undefined symbol: "
            "rhr_fixture_symbol_nobody_defines)");
  EXPECT_FALSE(contains(e.loader_message(), "Bad file descriptor")) << e.loader_message();
  EXPECT_EQ(e.loader_message().back(), 's') << e.loader_message();
}

TEST(Loader, NotASharedLibrary) {
  LoadError e = expect_load_error(fixture_loader(), "fx_text");
  EXPECT_EQ(e.code(), LoadErrorCode::NotALibrary);
  EXPECT_TRUE(contains(e.what(), "libfx_text.so")) << e.what();
  EXPECT_FALSE(e.loader_message().empty());
}

TEST(Loader, PlainLibraryWithoutDescriptor) {
  LoadError e = expect_load_error(fixture_loader(), "fx_plain");
  EXPECT_EQ(e.code(), LoadErrorCode::NoDescriptor);
  EXPECT_TRUE(contains(e.what(), "RHR_REGISTER_COMPONENT")) << e.what();
}

TEST(Loader, ManifestNamesAComponentTheBinaryDoesNotExport) {
  LoadError e = expect_load_error(fixture_loader(), "fx_ghost");
  EXPECT_EQ(e.code(), LoadErrorCode::ManifestMismatch);
  EXPECT_TRUE(contains(e.what(), "exports: fx_real_name")) << e.what();
}

TEST(Loader, ManifestKindDisagreesWithBinary) {
  LoadError e = expect_load_error(fixture_loader(), "fx_wrong_kind");
  EXPECT_EQ(e.code(), LoadErrorCode::ManifestMismatch);
  EXPECT_TRUE(contains(e.what(), "'transport'")) << e.what();
  EXPECT_TRUE(contains(e.what(), "'console'")) << e.what();
}

TEST(Loader, TwoPluginsWithOneNameIsAnError) {
  LoadError e = expect_load_error(fixture_loader(), "fx_twin");
  EXPECT_EQ(e.code(), LoadErrorCode::Duplicate);
  EXPECT_TRUE(contains(e.what(), "libfx_twin_a.so")) << e.what();
  EXPECT_TRUE(contains(e.what(), "libfx_twin_b.so")) << e.what();
}

TEST(Loader, LibraryNamedByManifestIsMissing) {
  LoadError e = expect_load_error(fixture_loader(), "fx_missing");
  EXPECT_EQ(e.code(), LoadErrorCode::LibraryMissing);
  EXPECT_TRUE(contains(e.what(), "libfx_missing.so")) << e.what();
}

TEST(Loader, WrongKindForTheCaller) {
  LoadError e = expect_load_error(fixture_loader(), "fx_good", rhr::sdk::Kind::Plant);
  EXPECT_EQ(e.code(), LoadErrorCode::KindMismatch);
  EXPECT_TRUE(contains(e.what(), "console, not a plant")) << e.what();
}

TEST(Loader, InvalidManifestIsRecordedNotFatal) {
  auto loader = fixture_loader();
  const auto& problems = loader.catalog().problems();
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].code(), LoadErrorCode::ManifestInvalid);
  EXPECT_TRUE(contains(problems[0].what(), "fx_broken_manifest.rhr.yaml:")) << problems[0].what();
  // The rest of the directory still loads.
  EXPECT_NO_THROW(loader.describe("fx_good"));
}

TEST(Loader, EveryBrokenFixtureFailsWithItsOwnCodeAndNeverCrashes) {
  auto loader = fixture_loader();
  const std::vector<std::pair<std::string, LoadErrorCode>> cases = {
      {"fx_no_factory", LoadErrorCode::NoFactory},
      {"fx_interface_major", LoadErrorCode::InterfaceMismatch},
      {"fx_sdk_major", LoadErrorCode::SdkVersionMismatch},
      {"fx_abi", LoadErrorCode::AbiMismatch},
      {"fx_ctor_throws", LoadErrorCode::ConstructorThrew},
      {"fx_unresolved", LoadErrorCode::UnresolvedSymbol},
      {"fx_text", LoadErrorCode::NotALibrary},
      {"fx_plain", LoadErrorCode::NoDescriptor},
      {"fx_ghost", LoadErrorCode::ManifestMismatch},
      {"fx_twin", LoadErrorCode::Duplicate},
      {"fx_missing", LoadErrorCode::LibraryMissing},
  };
  std::set<LoadErrorCode> seen;
  for (int round = 0; round < 3; ++round) {  // repeated loads hit the library cache
    for (const auto& [name, code] : cases) {
      EXPECT_EQ(expect_load_error(loader, name).code(), code) << name;
      seen.insert(code);
    }
  }
  EXPECT_EQ(seen.size(), cases.size());
  EXPECT_NO_THROW(loader.create("fx_good"));
}

TEST(Catalog, SearchPathReportsMissingAndNonDirectoryPlaces) {
  const fs::path dir = fs::temp_directory_path() / ("rhr_catalog_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "not_a_dir";
  std::ofstream(file) << "x";
  SearchPath p;
  p.add(dir / "nope", "test");
  p.add(file, "test");
  p.add(dir, "test");
  p.add(dir, "again");
  auto cat = PluginCatalog::discover(p);
  ASSERT_EQ(cat.searched().size(), 4u);
  EXPECT_EQ(cat.searched()[0].status, "does not exist");
  EXPECT_EQ(cat.searched()[1].status, "not a directory");
  EXPECT_EQ(cat.searched()[2].status, "0 manifests, 1 other files");
  EXPECT_EQ(cat.searched()[3].status, "already searched");
  EXPECT_TRUE(cat.entries().empty());
  fs::remove_all(dir);
}

// A manifest is read only up to 1 MiB and 64 levels of nesting; deeper text once went to
// yaml-cpp, whose guard answered "bad file". Either is one invalid manifest, not a crash.
TEST(Catalog, DeepAndOversizedManifestsAreInvalidWithThePlace) {
  const fs::path dir = fs::temp_directory_path() / ("rhr_manifests_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "deep.rhr.yaml")
      << "rhr_manifest: 1\ncomponents: " << std::string(200000, '[');
  std::ofstream(dir / "huge.rhr.yaml") << std::string((1u << 20) + 1, '#');
  SearchPath p;
  p.add(dir, "test");
  const auto cat = PluginCatalog::discover(p);
  EXPECT_TRUE(cat.entries().empty());
  ASSERT_EQ(cat.problems().size(), 2u);
  EXPECT_EQ(cat.problems()[0].reason(),
            (dir / "deep.rhr.yaml").string() + ":2:76: nesting is too deep: more than 64 levels");
  EXPECT_EQ(cat.problems()[1].reason(),
            (dir / "huge.rhr.yaml").string() +
                ": cannot read manifest: file is 1048577 bytes; the limit is 1048576 (1 MiB)");
  EXPECT_EQ(cat.searched()[0].status, "0 manifests, 2 invalid");
  fs::remove_all(dir);
}

TEST(Catalog, ColonListAndEnvironment) {
  SearchPath p;
  p.add_list("/a:/b::/c", "list");
  ASSERT_EQ(p.dirs.size(), 3u);
  EXPECT_EQ(p.dirs[2].first, "/c");
  ::setenv("RHR_PLUGIN_PATH", "/env1:/env2", 1);
  auto s = SearchPath::standard({"/explicit"});
  ::unsetenv("RHR_PLUGIN_PATH");
  ASSERT_GE(s.dirs.size(), 4u);
  EXPECT_EQ(s.dirs[0].first, "/explicit");
  EXPECT_EQ(s.dirs[1].second, "RHR_PLUGIN_PATH");
  EXPECT_EQ(s.dirs[3].second, "install prefix");
}
