#include "bldc/config/config_file.hpp"

#include <fmt/core.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>
#include <type_traits>

#include "fields.hpp"

namespace bldc::config {
namespace {

using detail::Key;
using detail::VisitFields;

template <class T>
struct IsOptional : std::false_type {};
template <class T>
struct IsOptional<std::optional<T>> : std::true_type {};

std::string_view Leaf(std::string_view path) {
  const auto dot = path.rfind('.');
  return dot == std::string_view::npos ? path : path.substr(dot + 1);
}

std::string_view Parent(std::string_view path) {
  const auto dot = path.rfind('.');
  return dot == std::string_view::npos ? std::string_view{} : path.substr(0, dot);
}

std::string TypeName(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
    case toml::node_type::time:
    case toml::node_type::date_time:
      return "a date/time";
    default:
      return "nothing";
  }
}

std::string Quoted(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) {
      out += fmt::format("\\u{:04X}", static_cast<unsigned>(static_cast<unsigned char>(ch)));
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

/// Shortest round-trip form, always a TOML float ("100.0", not the integer "100").
std::string FloatText(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string Choices(const std::vector<std::string_view>& choices) {
  std::string s;
  for (std::size_t k = 0; k < choices.size(); ++k) {
    s += (k == 0 ? "" : k + 1 == choices.size() ? " or " : ", ");
    s += Quoted(choices[k]);
  }
  return s;
}

struct Problem {
  std::uint32_t line = 0;
  std::uint32_t column = 0;
  std::string text;
};

/// Reads each schema key found in the document into its field, checking its type.
class Reader {
 public:
  Reader(const toml::table& root, const std::string& source, Origins& origins,
         std::vector<Problem>& problems)
      : root_(root), source_(source), origins_(origins), problems_(problems) {}

  void Section(std::string_view name, std::string_view) { sections_.insert(std::string(name)); }

  template <class T>
  void operator()(const Key& k, T& field) {
    keys_.insert(std::string(k.path));
    const toml::node* n = root_.at_path(k.path).node();
    if (n == nullptr) return;
    const std::string where = Where(*n);
    origins_.where[std::string(k.path)] = where;
    if constexpr (IsOptional<T>::value) {
      typename T::value_type value{};
      if (Read(k, *n, value)) field = value;
    } else {
      Read(k, *n, field);
    }
  }

  const std::set<std::string>& keys() const { return keys_; }
  const std::set<std::string>& sections() const { return sections_; }

  std::string Where(const toml::node& n) const {
    return fmt::format("{}:{}:{}", source_, n.source().begin.line, n.source().begin.column);
  }
  void Add(const toml::node& n, std::string text) {
    problems_.push_back(
        {n.source().begin.line, n.source().begin.column, Where(n) + ": " + std::move(text)});
  }

 private:
  bool Expect(const Key& k, const toml::node& n, const char* what) {
    Add(n, fmt::format("{}: expected {}, got {}", k.path, what, TypeName(n)));
    return false;
  }
  bool Read(const Key& k, const toml::node& n, double& out) {
    if (const auto v = n.value_exact<double>()) {
      out = *v;
    } else if (const auto i = n.value_exact<std::int64_t>()) {
      out = static_cast<double>(*i);
    } else {
      return Expect(k, n, "a number");
    }
    return true;
  }
  bool Read(const Key& k, const toml::node& n, std::int64_t& out) {
    const auto v = n.value_exact<std::int64_t>();
    if (!v) return Expect(k, n, "an integer");
    out = *v;
    return true;
  }
  bool Read(const Key& k, const toml::node& n, bool& out) {
    const auto v = n.value_exact<bool>();
    if (!v) return Expect(k, n, "true or false");
    out = *v;
    return true;
  }
  bool Read(const Key& k, const toml::node& n, std::string& out) {
    const auto v = n.value_exact<std::string>();
    if (!v) return Expect(k, n, "a string");
    if (!k.choices.empty() &&
        std::find(k.choices.begin(), k.choices.end(), *v) == k.choices.end()) {
      Add(n, fmt::format("{}: must be {}, got {}", k.path, Choices(k.choices), Quoted(*v)));
      return false;
    }
    out = *v;
    return true;
  }
  bool Read(const Key& k, const toml::node& n, std::vector<std::int64_t>& out) {
    const toml::array* a = n.as_array();
    if (a == nullptr) return Expect(k, n, "an array of integers");
    std::vector<std::int64_t> values;
    for (const toml::node& e : *a) {
      const auto v = e.value_exact<std::int64_t>();
      if (!v) return Expect(k, e, "an array of integers");
      values.push_back(*v);
    }
    out = std::move(values);
    return true;
  }
  bool Read(const Key& k, const toml::node& n, std::vector<LoadStep>& out) {
    const toml::array* a = n.as_array();
    if (a == nullptr) return Expect(k, n, "an array of tables { t_s = ..., tau_Nm = ... }");
    std::vector<LoadStep> steps;
    bool ok = true;
    for (std::size_t idx = 0; idx < a->size(); ++idx) {
      const toml::node& e = *a->get(idx);
      const toml::table* t = e.as_table();
      const std::string name = fmt::format("{}[{}]", k.path, idx);
      if (t == nullptr) {
        Add(e, fmt::format("{}: expected a table {{ t_s = ..., tau_Nm = ... }}, got {}", name,
                           TypeName(e)));
        ok = false;
        continue;
      }
      LoadStep step;
      for (const auto& [member, value] : *t) {
        double* target = member.str() == "t_s"      ? &step.t_s
                         : member.str() == "tau_Nm" ? &step.tau_Nm
                                                    : nullptr;
        if (target == nullptr) {
          Add(value, fmt::format("{}: unknown key '{}' (known: t_s, tau_Nm)", name, member.str()));
          ok = false;
        } else if (!Read(Key{name + "." + std::string(member.str()), ""}, value, *target)) {
          ok = false;
        }
      }
      for (const char* member : {"t_s", "tau_Nm"}) {
        if (!t->contains(member)) {
          Add(e, fmt::format("{}: missing {}", name, member));
          ok = false;
        }
      }
      steps.push_back(step);
    }
    if (ok) out = std::move(steps);
    return ok;
  }

  const toml::table& root_;
  const std::string& source_;
  Origins& origins_;
  std::vector<Problem>& problems_;
  std::set<std::string> keys_;
  std::set<std::string> sections_;
};

/// Every key of the document that the schema does not know, and tables where a value belongs.
void CheckUnknown(const toml::table& table, const std::string& prefix, Reader& reader,
                  const std::set<std::string>& keys, const std::set<std::string>& sections) {
  for (const auto& [name, node] : table) {
    const std::string path =
        prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    if (keys.count(path) != 0) continue;  // the reader checked its type
    if (sections.count(path) != 0) {
      if (const toml::table* sub = node.as_table()) {
        CheckUnknown(*sub, path, reader, keys, sections);
      } else {
        reader.Add(node,
                   fmt::format("{}: expected a table [{}], got {}", path, path, TypeName(node)));
      }
      continue;
    }
    std::string known;
    for (const std::string& k : keys) {
      if (Parent(k) == prefix) known += (known.empty() ? "" : ", ") + std::string(Leaf(k));
    }
    for (const std::string& s : sections) {
      if (Parent(s) == prefix) known += (known.empty() ? "[" : ", [") + s + "]";
    }
    reader.Add(node, fmt::format("unknown key '{}' ({}: {})", path,
                                 prefix.empty() ? "sections" : "known in [" + prefix + "]", known));
  }
}

/// Writes each key as TOML under its section header, with its doc as a comment.
class Writer {
 public:
  void Section(std::string_view name, std::string_view doc) {
    section_ = name;
    out_ += "\n";
    // The section's doc as comment lines of at most ~96 columns.
    std::string line = "#";
    std::istringstream words{std::string(doc)};
    for (std::string word; words >> word;) {
      if (line.size() + 1 + word.size() > 96) {
        out_ += line + "\n";
        line = "#";
      }
      line += " " + word;
    }
    out_ += fmt::format("{}\n[{}]\n", line, name);
  }

  template <class T>
  void operator()(const Key& k, const T& field) {
    const std::string_view leaf = k.path.substr(section_.size() + 1);
    if constexpr (IsOptional<T>::value) {
      if (field.has_value()) {
        Line(leaf, Text(*field), k.doc);
      } else {
        Line(fmt::format("# {}", leaf), "(unset)", k.doc);
      }
    } else {
      Line(leaf, Text(field), k.doc);
    }
  }

  std::string str() const { return out_; }

 private:
  void Line(std::string_view lhs, const std::string& value, std::string_view doc) {
    std::string line = fmt::format("{} = {}", lhs, value);
    if (line.size() < 40) line.resize(40, ' ');
    out_ += fmt::format("{}  # {}\n", line, doc);
  }
  static std::string Text(double v) { return FloatText(v); }
  static std::string Text(std::int64_t v) { return std::to_string(v); }
  static std::string Text(bool v) { return v ? "true" : "false"; }
  static std::string Text(const std::string& v) { return Quoted(v); }
  static std::string Text(const std::vector<std::int64_t>& v) {
    std::string s = "[";
    for (std::size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + std::to_string(v[k]);
    return s + "]";
  }
  static std::string Text(const std::vector<LoadStep>& v) {
    std::string s = "[";
    for (std::size_t k = 0; k < v.size(); ++k) {
      s += fmt::format("{}{{ t_s = {}, tau_Nm = {} }}", k ? ", " : "", FloatText(v[k].t_s),
                       FloatText(v[k].tau_Nm));
    }
    return s + "]";
  }

  std::string_view section_;
  std::string out_;
};

[[noreturn]] void Throw(std::vector<Problem> problems) {
  std::stable_sort(problems.begin(), problems.end(), [](const Problem& a, const Problem& b) {
    return std::tie(a.line, a.column) < std::tie(b.line, b.column);
  });
  std::string text;
  for (const Problem& p : problems) text += (text.empty() ? "" : "\n") + p.text;
  throw ConfigError(text);
}

}  // namespace

std::string Origins::Describe(std::string_view key) const {
  if (const auto it = where.find(std::string(key)); it != where.end()) return it->second;
  return file.empty() ? std::string("default") : file + " (default value)";
}

std::string Origins::Error(std::string_view key, std::string_view problem) const {
  return fmt::format("{}: {}: {}", Describe(key), key, problem);
}

LoadedConfig ParseConfigText(std::string_view text, const std::string& source,
                             const BenchConfig& defaults) {
  LoadedConfig loaded{defaults, {}};
  loaded.origins.file = source;
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: {}", source, e.source().begin.line,
                                  e.source().begin.column, e.description()));
  }
  std::vector<Problem> problems;
  Reader reader(root, source, loaded.origins, problems);
  VisitFields(loaded.config, reader);
  CheckUnknown(root, "", reader, reader.keys(), reader.sections());
  if (!problems.empty()) Throw(std::move(problems));
  return loaded;
}

LoadedConfig LoadConfigFile(const std::string& path, const BenchConfig& defaults) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(fmt::format("{}: cannot open the configuration file", path));
  std::ostringstream text;
  text << in.rdbuf();
  return ParseConfigText(text.str(), path, defaults);
}

std::string ToToml(const BenchConfig& c, std::string_view header) {
  Writer w;
  VisitFields(c, w);
  std::string out;
  std::istringstream lines{std::string(header)};
  for (std::string line; std::getline(lines, line);) out += "# " + line + "\n";
  return out + w.str();
}

bool SameValues(const BenchConfig& a, const BenchConfig& b) { return ToToml(a) == ToToml(b); }

std::string NameKey(const Origins& origins, std::string_view message,
                    std::initializer_list<FieldKey> fields, std::string_view fallback_key) {
  const FieldKey* best = nullptr;
  for (const FieldKey& f : fields) {
    if (message.substr(0, f.field.size()) == f.field &&
        (best == nullptr || f.field.size() > best->field.size())) {
      best = &f;
    }
  }
  if (best == nullptr) return origins.Error(fallback_key, message);
  // Drop the validator's own name for the field (its first word): the key replaces it.
  std::string_view rest = message.substr(std::min(message.find_first_of(" :"), message.size()));
  while (!rest.empty() && (rest.front() == ' ' || rest.front() == ':')) rest.remove_prefix(1);
  return origins.Error(best->key, rest);
}

void ValidateBench(const LoadedConfig& loaded) {
  const BenchConfig& c = loaded.config;
  const Origins& o = loaded.origins;
  if (const std::string m = core::ValidateMotorParams(c.motor); !m.empty()) {
    throw ConfigError(NameKey(o, m,
                              {{"Rs_Ohm", "motor.Rs_Ohm"},
                               {"L_H", "motor.L_H"},
                               {"ep_Nm_A", "motor.ep_Nm_A"},
                               {"J_kgm2", "motor.J_kgm2"}},
                              "motor"));
  }
  if (c.scenario.seed < 0) {
    throw ConfigError(
        o.Error("scenario.seed", fmt::format("must be >= 0, got {}", c.scenario.seed)));
  }
  for (std::size_t k = 0; k < c.scenario.load_steps.size(); ++k) {
    const LoadStep& s = c.scenario.load_steps[k];
    if (!(std::isfinite(s.t_s) && s.t_s >= 0.0 && std::isfinite(s.tau_Nm))) {
      throw ConfigError(
          o.Error("scenario.load_steps", fmt::format("step {} needs a finite t_s >= 0 and a finite "
                                                     "tau_Nm, got t_s = {}, tau_Nm = {}",
                                                     k, s.t_s, s.tau_Nm)));
    }
  }
  const auto& phases = c.identification.phases;
  for (std::size_t k = 0; k < phases.size(); ++k) {
    if (phases[k] < 1 || phases[k] > 3 ||
        std::find(phases.begin(), phases.begin() + static_cast<std::ptrdiff_t>(k), phases[k]) !=
            phases.begin() + static_cast<std::ptrdiff_t>(k)) {
      throw ConfigError(o.Error("identification.phases",
                                fmt::format("phases are 1, 2 or 3, each once; got {}", phases[k])));
    }
  }
  if (const std::string m = core::ValidateDriveControllerConfig(MakeDriveControllerConfig(c));
      !m.empty()) {
    throw ConfigError(NameKey(o, m,
                              {{"period_s", "loop.period_us"},
                               {"limits.phase_voltage_limit_V", "limits.phase_voltage_limit_V"},
                               {"limits.current_limit_A", "limits.current_limit_A"},
                               {"excitation.amplitude_V", "identification.amplitude_V"},
                               {"excitation.omega_ref_rad_s", "identification.omega_ref_rad_s"},
                               {"excitation.current_limit_A", "limits.current_limit_A"},
                               {"excitation.foldback_fraction", "identification.foldback_fraction"},
                               {"excitation.recovery_per_s", "identification.recovery_per_s"},
                               {"excitation.min_gain", "identification.min_gain"},
                               {"excitation.initial_gain", "identification.initial_gain"},
                               {"velocity.zeta", "gains.velocity.zeta"},
                               {"velocity.omega_n_rad_s", "gains.velocity.omega_n_rad_s"},
                               {"current.zeta", "gains.current.zeta"},
                               {"current.omega_n_rad_s", "gains.current.omega_n_rad_s"},
                               {"reference.constant_rad_s", "scenario.reference.constant_rad_s"},
                               {"reference.paper: need 0 < t1_s < t2_s", "scenario.reference.t2_s"},
                               {"reference.paper", "scenario.reference"},
                               {"electrical.use_phase", "identification.phases"},
                               {"electrical.min_rcond", "identification.min_rcond"},
                               {"mechanical.min_time_s", "identification.mechanical_min_time_s"},
                               {"emf_advance_periods", "gains.emf_advance_periods"},
                               {"max_missed_samples", "loop.drive.max_missed"},
                               {"over_current_trip_A", "limits.over_current_trip_A"},
                               {"over_speed_trip_rad_s", "limits.over_speed_trip_rad_s"}},
                              "limits"));
  }
}

}  // namespace bldc::config
