#include "actiond/app/option_table.hpp"

#include "actiond/core/error.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <cctype>
#include <map>
#include <set>

namespace actiond::app {

std::string toml_quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

namespace {

std::string format_double(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::string: return "a string";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    default: return "a date or time";
  }
}

}  // namespace

void OptionTable::section(const std::string& name, const std::string& comment) {
  current_ = name;
  sections_.emplace_back(name, comment);
}

void OptionTable::add(const std::string& key, bool& field, const std::string& comment) {
  bool* f = &field;
  entries_.push_back({current_, key, comment,
                      [f](const toml::node& n) -> std::string {
                        if (!n.is_boolean()) return std::string("expected true or false, got ") + type_name(n);
                        *f = n.as_boolean()->get();
                        return "";
                      },
                      [f] { return std::string(*f ? "true" : "false"); }});
}

void OptionTable::add(const std::string& key, int& field, int lo, int hi, const std::string& comment) {
  int* f = &field;
  entries_.push_back({current_, key, comment,
                      [f, lo, hi](const toml::node& n) -> std::string {
                        if (!n.is_integer()) return std::string("expected an integer, got ") + type_name(n);
                        int64_t v = n.as_integer()->get();
                        if (v < lo || v > hi) return fmt::format("{} is out of range [{}, {}]", v, lo, hi);
                        *f = int(v);
                        return "";
                      },
                      [f] { return std::to_string(*f); }});
}

void OptionTable::add(const std::string& key, double& field, double lo, double hi, const std::string& comment) {
  double* f = &field;
  entries_.push_back({current_, key, comment,
                      [f, lo, hi](const toml::node& n) -> std::string {
                        double v;
                        if (n.is_floating_point()) v = n.as_floating_point()->get();
                        else if (n.is_integer()) v = double(n.as_integer()->get());
                        else return std::string("expected a number, got ") + type_name(n);
                        if (!(v >= lo && v <= hi))
                          return fmt::format("{} is out of range [{}, {}]", v, lo, hi);
                        *f = v;
                        return "";
                      },
                      [f] { return format_double(*f); }});
}

void OptionTable::add(const std::string& key, std::string& field, const std::string& comment,
                      std::vector<std::string> choices) {
  std::string* f = &field;
  std::string full_comment = comment;
  if (!choices.empty()) {
    full_comment += " (";
    for (size_t i = 0; i < choices.size(); ++i) full_comment += (i ? " | " : "") + choices[i];
    full_comment += ")";
  }
  entries_.push_back({current_, key, full_comment,
                      [f, choices](const toml::node& n) -> std::string {
                        if (!n.is_string()) return std::string("expected a string, got ") + type_name(n);
                        std::string v = n.as_string()->get();
                        if (!choices.empty()) {
                          bool ok = false;
                          for (auto& c : choices) ok |= (c == v);
                          if (!ok) {
                            std::string list;
                            for (size_t i = 0; i < choices.size(); ++i) list += (i ? ", " : "") + choices[i];
                            return "'" + v + "' is not one of " + list;
                          }
                        }
                        *f = v;
                        return "";
                      },
                      [f] { return toml_quote(*f); }});
}

void OptionTable::add_choice(const std::string& key, const std::string& comment, std::vector<std::string> choices,
                             std::function<void(size_t)> set, std::function<size_t()> get) {
  std::string full_comment = comment + " (";
  for (size_t i = 0; i < choices.size(); ++i) full_comment += (i ? " | " : "") + choices[i];
  full_comment += ")";
  entries_.push_back({current_, key, full_comment,
                      [choices, set](const toml::node& n) -> std::string {
                        if (!n.is_string()) return std::string("expected a string, got ") + type_name(n);
                        const std::string v = n.as_string()->get();
                        for (size_t i = 0; i < choices.size(); ++i)
                          if (choices[i] == v) {
                            set(i);
                            return "";
                          }
                        std::string list;
                        for (size_t i = 0; i < choices.size(); ++i) list += (i ? ", " : "") + choices[i];
                        return "'" + v + "' is not one of " + list;
                      },
                      [choices, get] {
                        const size_t i = get();
                        return toml_quote(i < choices.size() ? choices[i] : "?");
                      }});
}

void OptionTable::add(const std::string& key, std::vector<std::string>& field, const std::string& comment) {
  auto* f = &field;
  entries_.push_back({current_, key, comment,
                      [f](const toml::node& n) -> std::string {
                        auto* arr = n.as_array();
                        if (!arr) return std::string("expected an array of strings, got ") + type_name(n);
                        std::vector<std::string> v;
                        for (auto& e : *arr) {
                          if (!e.is_string()) return "expected an array of strings";
                          v.push_back(e.as_string()->get());
                        }
                        *f = std::move(v);
                        return "";
                      },
                      [f] {
                        std::string s = "[";
                        for (size_t i = 0; i < f->size(); ++i) s += (i ? ", " : "") + toml_quote((*f)[i]);
                        return s + "]";
                      }});
}

void OptionTable::add_custom(const std::string& key, const std::string& comment,
                             std::function<std::string(const toml::node&)> parse,
                             std::function<std::string()> dump) {
  entries_.push_back({current_, key, comment, std::move(parse), std::move(dump), true});
}

struct OptionLoader {
  const OptionTable& table;
  std::string origin;
  std::vector<std::string> errors;
  std::map<std::string, const OptionTable::Entry*> by_key;
  std::set<std::string> sections;

  void error(const toml::node& n, const std::string& key, const std::string& what) {
    errors.push_back(fmt::format("{}:{}: {}: {}", origin, n.source().begin.line, key, what));
  }

  void walk(const toml::table& t, const std::string& prefix) {
    for (auto&& [k, v] : t) {
      std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      if (auto it = by_key.find(key); it != by_key.end()) {
        if (std::string e = it->second->parse(v); !e.empty()) error(v, key, e);
      } else if (v.is_table() && sections.count(key)) {
        walk(*v.as_table(), key);
      } else {
        error(v, key, sections.count(prefix) || prefix.empty() ? "unknown option" : "unknown section");
      }
    }
  }
};

static void apply(OptionTable& self, const std::vector<OptionTable::Entry>& entries,
                  const std::vector<std::pair<std::string, std::string>>& sections, const toml::table& root,
                  const std::string& origin) {
  OptionLoader loader{self, origin, {}, {}, {}};
  for (auto& e : entries) loader.by_key[e.section.empty() ? e.key : e.section + "." + e.key] = &e;
  for (auto& [name, _] : sections) {
    // "a.b" also makes "a" a section that may be walked into.
    for (size_t p = name.find('.'); p != std::string::npos; p = name.find('.', p + 1))
      loader.sections.insert(name.substr(0, p));
    loader.sections.insert(name);
  }
  loader.walk(root, "");
  if (!loader.errors.empty()) {
    std::string msg = "invalid configuration:";
    for (auto& e : loader.errors) msg += "\n  " + e;
    throw InputError(msg);
  }
}

void OptionTable::load_override(const std::string& kv) {
  // SECTION.KEY=VALUE, or KEY=VALUE for the keys at the top of the file (input, model, log_level).
  auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0) throw InputError("--set " + kv + ": expected SECTION.KEY=VALUE (or KEY=VALUE for a top-level key)");
  auto dot = kv.rfind('.', eq);
  const bool top = dot == std::string::npos;
  std::string section = top ? "" : kv.substr(0, dot), key = kv.substr(top ? 0 : dot + 1, top ? eq : eq - dot - 1),
              value = kv.substr(eq + 1);
  bool literal = value == "true" || value == "false" || value.starts_with('"') || value.starts_with('[') ||
                 (!value.empty() && (std::isdigit((unsigned char)value[0]) || value[0] == '-' || value[0] == '.'));
  if (!literal) value = "\"" + value + "\"";
  load_string((top ? "" : "[" + section + "]\n") + key + " = " + value + "\n", "--set " + kv);
}

void OptionTable::load_string(const std::string& text, const std::string& origin) {
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}: {}", origin, e.source().begin.line, e.description()));
  }
  apply(*this, entries_, sections_, root, origin);
}

void OptionTable::load_file(const std::string& path) {
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    if (e.source().begin.line == 0 || !e.source().path)
      throw InputError("cannot read config file '" + path + "': " + std::string(e.description()));
    throw InputError(fmt::format("{}:{}: {}", path, e.source().begin.line, e.description()));
  }
  apply(*this, entries_, sections_, root, path);
}

std::string OptionTable::dump() const {
  std::string out;
  for (auto& [name, comment] : sections_) {
    if (!out.empty()) out += "\n";
    if (!comment.empty()) out += "# " + comment + "\n";
    if (!name.empty()) out += "[" + name + "]\n";
    for (auto& e : entries_) {
      if (e.section != name) continue;
      if (e.custom) {
        out += "# " + e.comment + "\n" + e.dump();
        if (!out.empty() && out.back() != '\n') out += "\n";
      } else {
        out += "# " + e.comment + "\n" + e.key + " = " + e.dump() + "\n";
      }
    }
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> OptionTable::values() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (auto& e : entries_) out.emplace_back(e.section.empty() ? e.key : e.section + "." + e.key, e.dump());
  return out;
}

}  // namespace actiond::app
