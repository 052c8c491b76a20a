#pragma once
/// Reading and writing the bench configuration as TOML (toml++), with where each value came
/// from, and the checks that name the key and its file and line.

#include <map>
#include <stdexcept>
#include <string>
#include <string_view>

#include "bldc/config/bench_config.hpp"

namespace bldc::config {

/// A bad configuration: the message names the file (and line and column) or the flag, and the
/// key. Start-up only; the programs print it and exit 2.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where each key's value came from: "FILE:LINE:COL" or "--flag"; keys left at their default
/// are absent.
struct Origins {
  std::string file;                          ///< the --config file, empty when none
  std::map<std::string, std::string> where;  ///< key ("motor.Rs_Ohm") → origin

  /// "paper.toml:4:10" / "--Rs-Ohm", or for a default "FILE (default value)" / "default".
  std::string Describe(std::string_view key) const;
  /// "ORIGIN: KEY: problem", the form of every configuration error.
  std::string Error(std::string_view key, std::string_view problem) const;
};

struct LoadedConfig {
  BenchConfig config;
  Origins origins;
};

/// Parses TOML text on top of `defaults`. `source` names it in messages (the file's path).
/// Throws ConfigError listing every syntax error, unknown key, wrong type or bad choice
/// (one line each, "source:line:col: key: problem"). Range checks are ValidateBench's.
LoadedConfig ParseConfigText(std::string_view text, const std::string& source,
                             const BenchConfig& defaults);

/// As ParseConfigText, for a file; a missing or unreadable file is a ConfigError too.
LoadedConfig LoadConfigFile(const std::string& path, const BenchConfig& defaults);

/// The whole configuration as TOML that ParseConfigText reads back to the same values
/// (doubles in shortest round-trip form), with units in comments. `header` (if not empty)
/// becomes the leading comment. Unset optional keys are written as comments.
std::string ToToml(const BenchConfig& c, std::string_view header = {});

/// Equal when every key has the same value (compared through ToToml, which is exact).
bool SameValues(const BenchConfig& a, const BenchConfig& b);

/// The checks every program runs on the effective configuration (after the flags): every
/// key's range from the schema, then the rules across keys and the core's own validators
/// (ValidateMotorParams, ValidateDriveStateMachineConfig), whose refused field is mapped to the
/// key that fills it. Throws ConfigError "ORIGIN: KEY: problem", the origin being the file's
/// line, the flag, or the default.
void ValidateBench(const LoadedConfig& loaded);

/// The key that fills a field of the core's configurations as their validators name it
/// ("excitation.amplitude_V" → "identification.amplitude_V"; a key's own path maps to
/// itself), or "" when no key does.
std::string_view KeyForField(std::string_view field);

/// True when `path` is a key of the schema ("loop.drive.max_missed").
bool IsKey(std::string_view path);

/// `invalid` from a core validator as a ConfigError message naming its key and origin.
std::string KeyError(const Origins& origins, const core::Invalid& invalid);

}  // namespace bldc::config
