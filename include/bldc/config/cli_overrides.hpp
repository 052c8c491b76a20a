#pragma once
/// Command-line flags of the bench configuration, declared from its schema: every key a program
/// uses has its flag there (name, help, range or choices), so that a flag overrides the file:
/// defaults < --config FILE < flags. The range is checked on the flag's value at parsing and on
/// the file's value by ValidateBench, with the same words.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

// GCC 12 reports a false -Wnull-dereference inside libstdc++ when it inlines CLI11's string
// splitting; CLI11 is not ours to fix.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop

#include "bldc/config/config_file.hpp"

namespace bldc::config {

/// The path after --config FILE / --config=FILE in argv, if any (read before the flags are
/// declared, since the file's values are the flags' defaults).
std::optional<std::string> FindConfigPath(int argc, const char* const* argv);

/// Loads `path` (if any) on top of `defaults`, or the defaults alone. Throws ConfigError.
LoadedConfig LoadOrDefaults(const std::optional<std::string>& path, const BenchConfig& defaults);

/// Declares flags on a CLI::App bound to fields of a LoadedConfig. Start-up only.
class CliOverrides {
 public:
  /// `loaded` must outlive this object and must not move (options hold pointers into it).
  CliOverrides(CLI::App& app, LoadedConfig& loaded);

  /// Declares --config FILE and --print-config.
  void AddConfigFlags();

  /// Declares the flag of every schema key and preset that one of `programs` uses (a flag
  /// name is unique within a program). Each help line names its key.
  void DeclareFlags(Programs programs);

  /// The option declared for `key` by DeclareFlags, or nullptr.
  CLI::Option* OptionFor(std::string_view key) const;

  /// After app.parse(): records the flags given as the origins of their keys; a driver.socket
  /// set nowhere follows lcm.name (DefaultEmulatorSocket). Throws ConfigError for a
  /// --load-step or --schedule that does not parse.
  void Finish();

  bool print_config() const { return print_config_; }

 private:
  struct Binding {
    CLI::Option* option;
    std::vector<std::string> keys;
  };

  CLI::App& app_;
  LoadedConfig& loaded_;
  std::vector<Binding> bindings_;
  std::vector<std::string> load_steps_;  // --load-step texts, parsed by Finish
  std::vector<std::string> schedule_;    // --schedule texts, parsed by Finish
  std::string config_path_;
  bool print_config_ = false;
};

}  // namespace bldc::config
