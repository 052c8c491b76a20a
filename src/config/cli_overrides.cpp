#include "bldc/config/cli_overrides.hpp"

#include <fmt/core.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <type_traits>
#include <utility>

#include "fields.hpp"
#include "schema_checks.hpp"

namespace bldc::config {
namespace {

using detail::Bound;
using detail::Key;

CLI::Validator BoundValidator(const Bound& b) {
  return CLI::Validator(
      [b](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(text.c_str(), &end);
        const bool number = !text.empty() && errno == 0 && end == text.c_str() + text.size();
        return detail::CheckBound(b, number ? v : std::nan(""), text);
      },
      detail::DescribeBound(b));
}

/// Declares, for each key one of `programs` uses, its flag bound to the key's field.
class Declarer {
 public:
  Declarer(CLI::App& app, Programs programs, std::vector<std::string>& load_steps,
           std::vector<std::string>& schedule)
      : app_(app), programs_(programs), load_steps_(load_steps), schedule_(schedule) {}

  void Section(std::string_view, std::string_view) {}

  template <class T>
  void operator()(const Key& k, T& field) {
    if ((k.programs & programs_) == 0 || k.flag.empty()) return;
    const std::string flag(k.flag);
    const std::string help = fmt::format("{} ({})", k.doc, k.path);
    CLI::Option* o = nullptr;
    if constexpr (std::is_same_v<T, bool>) {
      const bool value = k.flag_sets;
      o = app_.add_flag_callback(
          flag, [&field, value] { field = value; }, help);
    } else if constexpr (std::is_same_v<T, double> || std::is_same_v<T, std::int64_t>) {
      o = app_.add_option(flag, field, help);
      o->capture_default_str();
      if (k.bound.kind != Bound::Kind::kAny) o->check(BoundValidator(k.bound));
    } else if constexpr (std::is_same_v<T, std::optional<double>>) {
      o = app_.add_option_function<double>(
          flag, [&field](const double& v) { field = v; }, help);
      if (k.bound.kind != Bound::Kind::kAny) o->check(BoundValidator(k.bound));
    } else if constexpr (std::is_same_v<T, std::string>) {
      o = app_.add_option(flag, field, help);
      o->capture_default_str();
      if (!k.choices.empty()) o->check(Member(k));
    } else if constexpr (std::is_same_v<T, std::optional<std::string>>) {
      o = app_.add_option_function<std::string>(
          flag, [&field](const std::string& v) { field = v; }, help);
      if (!k.choices.empty()) o->check(Member(k));
    } else if constexpr (std::is_same_v<T, std::vector<std::int64_t>>) {
      o = app_.add_option_function<std::string>(
          flag, [&field](const std::string& v) { field = *detail::ParseIntList(v); }, help);
      o->check(CLI::Validator(
          [](std::string& text) -> std::string {
            return detail::ParseIntList(text)
                       ? std::string()
                       : "expected integers separated by commas, got '" + text + "'";
          },
          "N[,N...]"));
    } else if constexpr (std::is_same_v<T, std::vector<LoadStep>>) {
      o = app_.add_option(flag, load_steps_, help);
      o->check(CLI::Validator(
          [](std::string& text) -> std::string {
            LoadStep step;
            return detail::ParseLoadStep(text, step);
          },
          "T_S:TAU_NM"));
    } else if constexpr (std::is_same_v<T, std::vector<core::ParameterChange>>) {
      o = app_.add_option(flag, schedule_, help);
      o->check(CLI::Validator(
          [](std::string& text) -> std::string {
            core::ParameterChange change;
            return detail::ParseScheduleChange(text, change);
          },
          "PARAM:KIND:START_S[:END_S]:TO"));
    } else {
      static_assert(sizeof(T) == 0, "a schema key of a type without a flag spelling");
    }
    declared_.emplace_back(o, std::string(k.path));
  }

  /// Each flag declared, with its key.
  std::vector<std::pair<CLI::Option*, std::string>> declared_;

 private:
  static CLI::Validator Member(const Key& k) {
    std::vector<std::string> choices(k.choices.begin(), k.choices.end());
    return CLI::IsMember(choices);
  }

  CLI::App& app_;
  Programs programs_;
  std::vector<std::string>& load_steps_;
  std::vector<std::string>& schedule_;
};

}  // namespace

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

void CliOverrides::DeclareFlags(Programs programs) {
  Declarer declarer(app_, programs, load_steps_, schedule_);
  detail::VisitFields(loaded_.config, declarer);
  for (auto& [option, key] : declarer.declared_) bindings_.push_back({option, {std::move(key)}});
  for (const detail::Preset& p : detail::Presets()) {
    if ((p.programs & programs) == 0) continue;
    auto apply = p.apply;
    CLI::Option* o = app_.add_flag_callback(
        std::string(p.flag), [this, apply] { apply(loaded_.config); }, std::string(p.doc));
    bindings_.push_back({o, std::vector<std::string>(p.keys.begin(), p.keys.end())});
  }
}

CLI::Option* CliOverrides::OptionFor(std::string_view key) const {
  for (const Binding& b : bindings_) {
    if (b.keys.size() == 1 && b.keys.front() == key) return b.option;
  }
  return nullptr;
}

void CliOverrides::Finish() {
  if (!load_steps_.empty()) {
    std::vector<LoadStep>& steps = loaded_.config.scenario.load_steps;
    steps.clear();
    for (const std::string& text : load_steps_) {
      LoadStep step;
      if (std::string problem = detail::ParseLoadStep(text, step); !problem.empty()) {
        throw ConfigError("--load-step: " + problem);
      }
      steps.push_back(step);
    }
  }
  if (!schedule_.empty()) {
    std::vector<core::ParameterChange>& changes = loaded_.config.scenario.schedule;
    changes.clear();
    for (const std::string& text : schedule_) {
      core::ParameterChange change;
      if (std::string problem = detail::ParseScheduleChange(text, change); !problem.empty()) {
        throw ConfigError("--schedule: " + problem);
      }
      changes.push_back(change);
    }
  }
  for (const Binding& b : bindings_) {
    if (b.option->count() == 0) continue;
    for (const std::string& key : b.keys) loaded_.origins.where[key] = b.option->get_name();
  }
  if (!loaded_.origins.where.contains("driver.socket")) {
    loaded_.config.driver.socket = DefaultEmulatorSocket(loaded_.config.lcm_name);
  }
}

}  // namespace bldc::config
