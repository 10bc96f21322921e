#pragma once
// The config file's schema: every option with its key, type, range, default and a one-line
// comment, bound to a field of a params struct. Loading a TOML file writes the fields it sets and
// rejects unknown keys, wrong types and out-of-range values with file, line and key; dumping
// writes the whole file with comments (config/actiond.toml is exactly that dump of the defaults).
#include "actiond/core/named_enum.hpp"

#include <functional>
#include <string>
#include <vector>

namespace toml {
inline namespace v3 {
class node;
}
}  // namespace toml

namespace actiond::app {

// A TOML basic string: the text in double quotes, with quotes and backslashes escaped.
std::string toml_quote(const std::string& s);

class OptionTable {
 public:
  // Starts a section ("perception" or "perception.voxel"); following options belong to it.
  void section(const std::string& name, const std::string& comment);

  void add(const std::string& key, bool& field, const std::string& comment);
  void add(const std::string& key, int& field, int lo, int hi, const std::string& comment);
  void add(const std::string& key, double& field, double lo, double hi, const std::string& comment);
  // A string; when `choices` is not empty the value must be one of them.
  void add(const std::string& key, std::string& field, const std::string& comment,
           std::vector<std::string> choices = {});
  // One of an enum's names (named_enum.hpp): the file says `type = "kelm"`, the field holds
  // ClassifierType::kelm; any other word is an error naming the key and the allowed names.
  template <NamedEnum E>
  void add(const std::string& key, E& field, const std::string& comment) {
    add_choice(key, comment, enum_names<E>(), [&field](size_t i) { field = E(i); }, [&field] { return size_t(field); });
  }
  void add(const std::string& key, std::vector<std::string>& field, const std::string& comment);
  // Anything else (e.g. an array of tables): `parse` reads the node and returns "" or an error
  // text; `dump` returns the TOML text of the current value (may be a commented example).
  void add_custom(const std::string& key, const std::string& comment,
                  std::function<std::string(const toml::node&)> parse, std::function<std::string()> dump);

  // Applies a TOML file; throws InputError listing every problem as "FILE:LINE: key: what".
  void load_file(const std::string& path);
  // Applies TOML text (`origin` names it in errors).
  void load_string(const std::string& text, const std::string& origin);
  // One override from a command line, "SECTION.KEY=VALUE" (the tools' --set): the value is TOML,
  // and a bare word is taken as a string. Throws InputError naming `kv`.
  void load_override(const std::string& kv);
  // The whole file: sections in order, each option preceded by its comment.
  std::string dump() const;
  // "key = value" per option (for GET /config and logs).
  std::vector<std::pair<std::string, std::string>> values() const;

  struct Entry {
    std::string section, key, comment;
    std::function<std::string(const toml::node&)> parse;  // "" on success
    std::function<std::string()> dump;
    bool custom = false;
  };
  const std::vector<Entry>& entries() const { return entries_; }
  const std::vector<std::pair<std::string, std::string>>& sections() const { return sections_; }

 private:
  friend struct OptionLoader;
  void add_choice(const std::string& key, const std::string& comment, std::vector<std::string> choices,
                  std::function<void(size_t)> set, std::function<size_t()> get);
  std::vector<Entry> entries_;
  std::vector<std::pair<std::string, std::string>> sections_;  // name, comment
  std::string current_;
};

}  // namespace actiond::app
