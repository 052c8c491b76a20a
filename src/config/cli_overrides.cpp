#include "bldc/config/cli_overrides.hpp"

#include <fmt/core.h>

#include <cstring>

namespace bldc::config {

std::optional<std::string> FindConfigPath(int argc, const char* const* argv) {
  for (int k = 1; k < argc; ++k) {
    const std::string_view arg = argv[k];
    if (arg == "--") break;
    if (arg == "--config" && k + 1 < argc) return std::string(argv[k + 1]);
    if (arg.substr(0, 9) == "--config=") return std::string(arg.substr(9));
  }
  return std::nullopt;
}

LoadedConfig LoadOrDefaults(const std::optional<std::string>& path, const BenchConfig& defaults) {
  if (path) return LoadConfigFile(*path, defaults);
  return LoadedConfig{defaults, {}};
}

CliOverrides::CliOverrides(CLI::App& app, LoadedConfig& loaded) : app_(app), loaded_(loaded) {}

void CliOverrides::AddConfigFlags() {
  app_.add_option("--config", config_path_,
                  "bench configuration (TOML; see config/paper.toml); flags override it");
  app_.add_flag("--print-config", print_config_,
                "print the effective configuration as TOML and exit");
}

std::string CliOverrides::ToText(double v) { return fmt::format("{}", v); }

CLI::Option* CliOverrides::Flag(const std::string& flag, std::vector<std::string> keys,
                                std::function<void()> apply, const std::string& description) {
  CLI::Option* o = app_.add_flag_callback(flag, std::move(apply), description);
  Track(o, std::move(keys));
  return o;
}

void CliOverrides::Track(CLI::Option* option, std::vector<std::string> keys) {
  flags_.push_back({option, std::move(keys)});
}

void CliOverrides::Finish() {
  Origins& origins = loaded_.origins;
  // The flag's checks on the file's value (a flag's own value CLI11 has checked already).
  for (const Binding& b : bindings_) {
    if (b.option->count() > 0 || origins.where.count(b.key) == 0) continue;
    for (int k = 0;; ++k) {
      CLI::Validator* validator = nullptr;
      try {
        validator = b.option->get_validator(k);
      } catch (const CLI::OptionNotFound&) {
        break;
      }
      std::string text = b.text();
      if (std::string problem = (*validator)(text); !problem.empty()) {
        throw ConfigError(origins.Error(
            b.key, fmt::format("{} (the range of {})", problem, b.option->get_name())));
      }
    }
  }
  for (const Binding& b : bindings_) {
    if (b.option->count() > 0) origins.where[b.key] = b.option->get_name();
  }
  for (const FlagBinding& f : flags_) {
    if (f.option->count() == 0) continue;
    for (const std::string& key : f.keys) origins.where[key] = f.option->get_name();
  }
}

std::string CliOverrides::NameFlagKey(std::string_view message,
                                      std::string_view fallback_key) const {
  const Binding* best = nullptr;
  for (const Binding& b : bindings_) {
    const std::string name = b.option->get_name();
    if (message.substr(0, name.size()) == name &&
        (message.size() == name.size() || message[name.size()] == ' ') &&
        (best == nullptr || name.size() > best->option->get_name().size())) {
      best = &b;
    }
  }
  if (best == nullptr) return loaded_.origins.Error(fallback_key, message);
  return loaded_.origins.Error(best->key, message);
}

}  // namespace bldc::config
