// Fuzz target: the TOML bench configuration (bldc::config, toml++). The input is a config file.
// Parsing either succeeds or throws ConfigError (never another exception, never a crash);
// a parsed configuration that passes ValidateBench prints (ToToml) to TOML that parses back to
// the same values (SameValues) and validates again: --print-config output is always reusable.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "bldc/config/config_file.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using bldc::config::ConfigError;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const bldc::config::BenchConfig defaults{};
  bldc::config::LoadedConfig loaded;
  try {
    loaded = bldc::config::ParseConfigText(text, "fuzz.toml", defaults);
  } catch (const ConfigError&) {
    return 0;  // a bad file, reported with its key and line: the expected outcome
  }
  try {
    bldc::config::ValidateBench(loaded);
  } catch (const ConfigError&) {
    return 0;  // out of range, named
  }
  const std::string printed = bldc::config::ToToml(loaded.config);
  bldc::config::LoadedConfig again;
  try {
    again = bldc::config::ParseConfigText(printed, "printed.toml", defaults);
    bldc::config::ValidateBench(again);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "printed config does not re-parse: %s\n%s\n", e.what(), printed.c_str());
    BLDC_FUZZ_FAIL("ToToml output of a valid config is rejected");
  }
  BLDC_FUZZ_CHECK(bldc::config::SameValues(loaded.config, again.config));
  return 0;
}
