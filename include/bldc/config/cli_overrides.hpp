#pragma once
/// Command-line flags bound to bench-configuration keys, so that a flag overrides the file:
/// defaults < --config FILE < flags. The flag's own CLI11 checks (ranges, choices) also apply
/// to the file's value of its key, so a range is written once, at the flag.

#include <functional>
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

  /// A flag with a value, bound to `field` (a member of loaded.config) under `key`.
  template <class T>
  CLI::Option* Option(const std::string& flag, std::string_view key, T& field,
                      const std::string& description) {
    CLI::Option* o = app_.add_option(flag, field, description);
    o->capture_default_str();
    bindings_.push_back({o, std::string(key), [&field] { return ToText(field); }});
    return o;
  }

  /// A flag without value that runs `apply` and marks `keys` as set by it.
  CLI::Option* Flag(const std::string& flag, std::vector<std::string> keys,
                    std::function<void()> apply, const std::string& description);

  /// Marks an option declared elsewhere (e.g. a repeatable one) as setting `keys` when given.
  void Track(CLI::Option* option, std::vector<std::string> keys);

  /// After app.parse(): records the flags given as the origins of their keys, then runs each
  /// flag's checks on the value its key took from the file. Throws ConfigError naming the
  /// key, the file and the line.
  void Finish();

  bool print_config() const { return print_config_; }

  /// As NameKey, for messages that start with a flag ("--period-us must be ..."): names the
  /// flag's key and where its value came from; `fallback_key` when no bound flag starts it.
  std::string NameFlagKey(std::string_view message, std::string_view fallback_key) const;

 private:
  struct Binding {
    CLI::Option* option;
    std::string key;
    std::function<std::string()> text;  // the field's value as a flag would spell it
  };
  struct FlagBinding {
    CLI::Option* option;
    std::vector<std::string> keys;
  };
  static std::string ToText(const std::string& v) { return v; }
  static std::string ToText(double v);
  static std::string ToText(std::int64_t v) { return std::to_string(v); }
  static std::string ToText(bool v) { return v ? "true" : "false"; }

  CLI::App& app_;
  LoadedConfig& loaded_;
  std::vector<Binding> bindings_;
  std::vector<FlagBinding> flags_;
  std::string config_path_;
  bool print_config_ = false;
};

}  // namespace bldc::config
