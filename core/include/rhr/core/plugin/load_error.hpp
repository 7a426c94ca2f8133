#pragma once
/// @file
/// Typed plugin load errors: what was asked, where the runtime looked, what it found.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace rhr::core {

/// Why a plugin could not be found, loaded or instantiated.
enum class LoadErrorCode {
  NotFound,            ///< no manifest in the search path names the plugin
  Duplicate,           ///< two libraries provide the same name
  ManifestInvalid,     ///< a manifest is not a valid rhr manifest
  LibraryMissing,      ///< the manifest names a library file that does not exist
  NotALibrary,         ///< the file is not a loadable shared library
  UnresolvedSymbol,    ///< the library needs a symbol nothing provides
  LoaderFailed,        ///< the dynamic loader refused it for another reason
  NoDescriptor,        ///< the library exports no descriptor for the plugin
  NoFactory,           ///< the descriptor is there but the factory symbol is not
  DescriptorInvalid,   ///< the descriptor's layout or fields are unusable
  SdkVersionMismatch,  ///< built against an incompatible SDK
  AbiMismatch,         ///< built with another standard library / Eigen / OpenCV ABI
  InterfaceMismatch,   ///< built against an incompatible version of its interface
  KindMismatch,        ///< it is not of the kind the caller asked for
  ManifestMismatch,    ///< the manifest and the binary disagree
  ConstructorThrew,    ///< creating the component raised an exception
};

const char* to_string(LoadErrorCode code);

/// A location of the plugin search path and what the runtime saw there.
struct SearchedLocation {
  std::filesystem::path dir;
  std::string origin;  ///< "graph", "--path", "RHR_PLUGIN_PATH", "install prefix", ...
  std::string status;  ///< "3 manifests", "does not exist", "not a directory", ...
};

/// Thrown by the loader. what() is a complete, multi-line message for a user.
class LoadError : public std::runtime_error {
 public:
  LoadError(LoadErrorCode code, std::string plugin, std::string reason,
            std::vector<SearchedLocation> searched = {}, std::string found = {},
            std::string loader_message = {});

  LoadErrorCode code() const { return code_; }
  const std::string& plugin() const { return plugin_; }
  const std::string& reason() const { return reason_; }
  const std::vector<SearchedLocation>& searched() const { return searched_; }
  const std::string& found() const { return found_; }
  const std::string& loader_message() const { return loader_message_; }

 private:
  LoadErrorCode code_;
  std::string plugin_;
  std::string reason_;
  std::vector<SearchedLocation> searched_;
  std::string found_;
  std::string loader_message_;
};

}  // namespace rhr::core
