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
#include "schema_checks.hpp"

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

  bool Read(const Key& k, const toml::node& n, std::vector<core::ParameterChange>& out) {
    const toml::array* a = n.as_array();
    if (a == nullptr) return Expect(k, n, "an array of tables ([[scenario.schedule]])");
    std::vector<core::ParameterChange> changes;
    bool ok = true;
    for (std::size_t idx = 0; idx < a->size(); ++idx) {
      const toml::node& e = *a->get(idx);
      const toml::table* t = e.as_table();
      const std::string name = fmt::format("{}[{}]", k.path, idx);
      if (t == nullptr) {
        Add(e, fmt::format("{}: expected a table {{ param, kind, start_s, end_s, to }}, got {}",
                           name, TypeName(e)));
        ok = false;
        continue;
      }
      core::ParameterChange c{};
      bool has_end = false;
      for (const auto& [member, value] : *t) {
        const std::string m(member.str());
        std::string sub_path = name;  // outlives sub, whose path views it
        sub_path += ".";
        sub_path += m;
        const Key sub{sub_path, ""};
        if (m == "param" || m == "kind") {
          std::string text;
          if (!Read(sub, value, text)) {
            ok = false;
          } else if (m == "param") {
            if (const auto p = core::ParseScheduledParam(text)) {
              c.param = *p;
            } else {
              Add(value, fmt::format("{}: must be \"Rs_Ohm\", \"L_H\", \"ep_Nm_A\", "
                                     "\"J_kgm2\" or \"tau_load_Nm\", got {}",
                                     sub.path, Quoted(text)));
              ok = false;
            }
          } else if (const auto kind = core::ParseChangeKind(text)) {
            c.kind = *kind;
          } else {
            Add(value,
                fmt::format("{}: must be \"step\" or \"ramp\", got {}", sub.path, Quoted(text)));
            ok = false;
          }
        } else if (m == "start_s" || m == "end_s" || m == "to") {
          double* target = m == "start_s" ? &c.start_s : m == "end_s" ? &c.end_s : &c.to;
          if (!Read(sub, value, *target)) ok = false;
          has_end = has_end || m == "end_s";
        } else {
          Add(value, fmt::format("{}: unknown key '{}' (known: param, kind, start_s, end_s, to)",
                                 name, m));
          ok = false;
        }
      }
      for (const char* member : {"param", "kind", "start_s", "to"}) {
        if (!t->contains(member)) {
          Add(e, fmt::format("{}: missing {}", name, member));
          ok = false;
        }
      }
      if (c.kind == core::ChangeKind::kRamp && !has_end) {
        Add(e, fmt::format("{}: missing end_s (a ramp ends there)", name));
        ok = false;
      }
      if (c.kind == core::ChangeKind::kStep && !has_end) c.end_s = c.start_s;
      changes.push_back(c);
    }
    if (ok) out = std::move(changes);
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

  static std::string Text(const std::vector<core::ParameterChange>& v) {
    std::string s = "[";
    for (std::size_t k = 0; k < v.size(); ++k) {
      const core::ParameterChange& c = v[k];
      s += fmt::format("{}{{ param = {}, kind = {}, start_s = {}, ", k ? ", " : "",
                       Quoted(core::ToString(c.param)), Quoted(core::ToString(c.kind)),
                       FloatText(c.start_s));
      if (c.kind == core::ChangeKind::kRamp) s += fmt::format("end_s = {}, ", FloatText(c.end_s));
      s += fmt::format("to = {} }}", FloatText(c.to));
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

namespace {

/// Every key's value against its schema bound, in file order.
class BoundChecker {
 public:
  explicit BoundChecker(const Origins& origins) : origins_(origins) {}
  void Section(std::string_view, std::string_view) {}
  template <class T>
  void operator()(const Key& k, const T& field) {
    if constexpr (std::is_same_v<T, double> || std::is_same_v<T, std::int64_t>) {
      Check(k, static_cast<double>(field));
    } else if constexpr (std::is_same_v<T, std::optional<double>>) {
      if (field) Check(k, *field);
    }
  }

 private:
  void Check(const Key& k, double v) const {
    std::string problem = detail::CheckBound(k.bound, v, fmt::format("{}", v));
    if (problem.empty()) return;
    if (!k.flag.empty()) problem += fmt::format(" (the range of {})", k.flag);
    throw ConfigError(origins_.Error(k.path, problem));
  }
  const Origins& origins_;
};

/// Finds the key whose path or feeds name a field.
class FieldFinder {
 public:
  explicit FieldFinder(std::string_view field) : field_(field) {}
  void Section(std::string_view, std::string_view) {}
  template <class T>
  void operator()(const Key& k, const T&) {
    if (!found_.empty()) return;
    if (k.path == field_ || std::find(k.feeds.begin(), k.feeds.end(), field_) != k.feeds.end()) {
      found_ = k.path;
    }
  }
  std::string_view found() const { return found_; }

 private:
  std::string_view field_;
  std::string_view found_;
};

}  // namespace

std::string_view KeyForField(std::string_view field) {
  const BenchConfig defaults;
  FieldFinder finder(field);
  VisitFields(defaults, finder);
  return finder.found();
}

bool IsKey(std::string_view path) { return KeyForField(path) == path; }

std::string KeyError(const Origins& origins, const core::Invalid& invalid) {
  const std::string_view key = KeyForField(invalid.field());
  if (key.empty()) return origins.Error(invalid.field(), invalid.problem());
  return origins.Error(key, invalid.problem());
}

void ValidateBench(const LoadedConfig& loaded) {
  const BenchConfig& c = loaded.config;
  const Origins& o = loaded.origins;
  BoundChecker bounds(o);
  VisitFields(c, bounds);
  if (const core::Invalid m = core::ValidateMotorParams(c.motor).Within("motor"); !m.empty()) {
    throw ConfigError(KeyError(o, m));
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
  if (const core::Invalid m = core::ValidateParameterSchedule({c.scenario.schedule}); !m.empty()) {
    // "changes[k].field" → "scenario.schedule[k].field"
    throw ConfigError(o.Error("scenario.schedule", fmt::format("scenario.schedule{} {}",
                                                               m.field().substr(7), m.problem())));
  }
  if (c.scenario.friction.stiction_Nm < c.scenario.friction.coulomb_Nm) {
    throw ConfigError(o.Error(
        "scenario.friction.stiction_Nm",
        fmt::format("the breakaway torque {} N*m is below the Coulomb friction coulomb_Nm = {} "
                    "N*m (stiction is the larger)",
                    c.scenario.friction.stiction_Nm, c.scenario.friction.coulomb_Nm)));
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
  if (const std::string why = server::DriveNameProblem(c.lcm_name); !why.empty()) {
    throw ConfigError(o.Error("lcm.name", fmt::format("'{}' {}", c.lcm_name, why)));
  }
  if (const core::Invalid m = core::ValidateDriveStateMachineConfig(MakeDriveStateMachineConfig(c));
      !m.empty()) {
    throw ConfigError(KeyError(o, m));
  }
}

}  // namespace bldc::config
