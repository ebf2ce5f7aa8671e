// core/config.h — one TOML file for every part's parameters: defaults in code, validated once.
//
// Each part owns a plain config struct with its defaults and one `bind...Config(ConfigBinder&,
// Config&)` function that names each key with its range and documentation. The same function
// serves three jobs, so they never drift apart:
//   1. reading:  values present in the file replace the defaults, after type and range checks;
//   2. printing: `effective()` is the full configuration actually in force;
//   3. docs:     `exampleToml()` writes every key with its doc, unit, range and default.
// After every part has bound, `finish()` reports every bad value and every key nobody bound
// (unknown keys are errors, not silently ignored). Inner code may then assume values are valid.
//
// Bind a section's own values before its sub-sections (TOML puts keys under the last header).
#pragma once

#include <toml++/toml.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/enum_names.h"
#include "core/result.h"

namespace periscope::core {

template <class T>
struct Range {
  T min;
  T max;
};

// Problems that involve more than one key (workspace min below max, a log source without its
// file, ...), found by each part's validate() after binding. Every problem names its keys;
// all of them are reported together, with the binder's own, before anything starts.
class ConfigErrors {
 public:
  // `key` is the full dotted key ("robot.workspace_min_mm"), `why` says what is wrong.
  void add(std::string_view key, std::string_view why);
  // Adds the problem unless `ok`.
  void require(bool ok, std::string_view key, std::string_view why) {
    if (!ok) add(key, why);
  }
  bool empty() const { return lines_.empty(); }
  const std::vector<std::string>& lines() const { return lines_; }
  // Ok when empty, else "invalid configuration:" and one line per problem (as finish() words it).
  Status status() const;

 private:
  std::vector<std::string> lines_;
};

class ConfigBinder {
 public:
  explicit ConfigBinder(const toml::table* input);  // nullptr: defaults only

  ConfigBinder section(std::string_view name, std::string_view doc);

  void value(std::string_view key, double& v, Range<double> range, std::string_view doc);
  void value(std::string_view key, std::int64_t& v, Range<std::int64_t> range,
             std::string_view doc);
  void value(std::string_view key, int& v, Range<int> range, std::string_view doc);
  void value(std::string_view key, bool& v, std::string_view doc);
  void value(std::string_view key, std::string& v, std::string_view doc);  // free text, paths
  // A string never shown: effective() and errors hold "" in its place, so a passphrase read from
  // the file is never printed, dumped into a run folder or echoed in an error.
  void secret(std::string_view key, std::string& v, std::string_view doc);
  // A fixed-length list of numbers, each within `range`.
  template <std::size_t N>
  void value(std::string_view key, std::array<double, N>& v, Range<double> range,
             std::string_view doc) {
    numberList(key, v.data(), N, range, doc);
  }
  // A string that must be one of `allowed`.
  void choice(std::string_view key, std::string& v, std::initializer_list<std::string_view> allowed,
              std::string_view doc);
  // An enum spelled as one of the strings in `names` (the part's EnumNames table, so the
  // command line, messages and the file share one spelling).
  template <class E, std::size_t N>
  void choice(std::string_view key, E& v, const EnumNames<E, N>& names, std::string_view doc) {
    std::string current(enumName(names, v));
    std::vector<std::string_view> allowed;
    for (const auto& [n, e] : names) allowed.push_back(n);
    choiceImpl(key, current, allowed, doc);
    for (const auto& [n, e] : names)
      if (n == current) v = e;
  }

  // A key that is read no more: in no example, no effective configuration, but a file or an
  // override that still sets it is an error saying what took its place (`why`), not a bare
  // "unknown key", so an old configuration fails with the way to update it.
  void retired(std::string_view key, std::string_view why);

  // Top-level binder only: every error collected while binding, then every unknown key, as one
  // error with one line per problem.
  Status finish() const;
  // The same problems, one per line, without the heading (to merge with validate()'s).
  std::vector<std::string> problems() const;
  const toml::table& effective() const;
  std::string exampleToml() const;

 private:
  struct State;
  ConfigBinder(std::shared_ptr<State> state, std::string prefix, const toml::table* input,
               toml::table* output, std::size_t doc_section);
  const toml::node* lookup(std::string_view key);
  void document(std::string_view key, std::string_view doc, std::string_view constraint,
                const toml::node& value);
  void numberList(std::string_view key, double* v, std::size_t n, Range<double> range,
                  std::string_view doc);
  void choiceImpl(std::string_view key, std::string& v,
                  const std::vector<std::string_view>& allowed, std::string_view doc);
  void fail(std::string_view key, const toml::node* given, const std::string& why);
  std::string path(std::string_view key) const;

  std::shared_ptr<State> state_;
  std::string prefix_;
  const toml::table* input_;
  toml::table* output_;
  std::size_t doc_section_;
};

// Reads and parses a TOML file; errors name the file, line and column.
Result<toml::table> loadConfigFile(const std::filesystem::path& file);
// Applies one command-line override `dotted.key=value` to `table`. The value is read as a TOML
// value (numbers, true/false, [lists], "strings"); anything that is not valid TOML is taken as a
// bare string, so `--set capture.source=file` works without quotes.
Status applyConfigOverride(toml::table& table, std::string_view assignment);

}  // namespace periscope::core
