// Input configuration: a schema of known keys, and a TOML input file plus `--set` overrides validated against
// it (inputs/README.md). Every input problem is reported as one InputError that lists all diagnostics of a
// parse, one per line, each `FILE:LINE: key 'section.key': reason` (or `FILE:` without a line, or
// `--set (argument N):` for command-line overrides).
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace bplbm::core {

/// Type of a configuration value.
enum class KeyType { kInteger, kReal, kBoolean, kString, kRealList };

/// A typed configuration value; the alternatives are in the order of KeyType.
using Value = std::variant<std::int64_t, double, bool, std::string, std::vector<double>>;

/// Description of one known key. Members other than `type` have default initialisers, so designated
/// initialisers may leave them out.
struct KeySpec {
  /// Full dotted name, e.g. "domain.nx", "boundary.left.type".
  std::string name{};
  KeyType type;
  /// E.g. "cells", "m", "m^2/s", "Pa", "-" (dimensionless), "" for strings.
  std::string unit{};
  /// One-line description.
  std::string doc{};
  /// Default as TOML value text ("64", "0.1875", "\"trt\"", "true", "[1.0, 2.0]"); empty = no default.
  std::string default_text{};
  /// Must be given by the user (in file or --set).
  bool required = false;
  /// Allowed range; applies to kInteger, kReal and each kRealList element.
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false, max_exclusive = false;
  /// Allowed values for kString (empty = any string).
  std::vector<std::string> choices{};
};

/// The set of known keys. A key's section is everything before its last dot; every dotted prefix of a key
/// name is a section (a TOML table).
class Schema {
 public:
  /// Adds a key. Throws std::logic_error on a duplicate or malformed name (segments must be bare TOML keys:
  /// letters, digits, '_' and '-'), a name that is also a section of another key, an empty range, a
  /// required key with a default, or a default that fails the key's own checks.
  Schema& add(KeySpec spec);
  /// The key called `name`, nullptr if unknown.
  const KeySpec* find(std::string_view name) const;
  /// All keys, in insertion order.
  const std::vector<KeySpec>& keys() const;
  /// Documentation table in Markdown: "| key | type | unit | default | range / choices | description |".
  std::string markdown_table() const;

  /// True if `name` is a section (a proper dotted prefix of some key name).
  bool is_section(std::string_view name) const;
  /// The parsed default of `name`, nullptr if the key has none (or is unknown).
  const Value* default_value(std::string_view name) const;

 private:
  std::vector<KeySpec> keys_;
  std::vector<std::optional<Value>> defaults_;             // parallel to keys_
  std::map<std::string, std::size_t, std::less<>> index_;  // name -> position in keys_
  std::set<std::string, std::less<>> sections_;
};

/// One `--set section.key=value` command-line argument.
struct Override {
  std::string key;
  std::string value;
  int arg_index;  // position on the command line, used in messages as `--set (argument N)`
};

/// Parses one `--set` argument "section.key=value" (whitespace around key and value is ignored); throws
/// InputError naming the argument if there is no '=', an empty or malformed key, or an empty value.
Override parse_set_argument(std::string_view arg, int arg_index);

/// A validated configuration: values from the input file and overrides, with schema defaults.
class Config {
 public:
  /// Parses `text` (the contents of `filename`), applies `overrides` (later wins over file), validates
  /// against `schema` (which is copied). A --set value for a kString key is taken raw (one pair of
  /// surrounding quotes,
  /// '"' or '\'', is removed); for other types it is parsed as a TOML value ("64", "1e-3", "true",
  /// "[20e3, 40e3]"). An Integer key given 64.0 is a type error; a Real key given an integer (64) is
  /// accepted. An override of an unknown key is an error like in the file. Throws one InputError listing
  /// every problem.
  static Config parse(std::string_view text, const std::string& filename, const Schema& schema,
                      const std::vector<Override>& overrides);

  /// The string value `key` ("section.name") would have, read without validation from `text` and the
  /// overrides (the last override wins, one pair of quotes removed), or none where it is not given or the
  /// text is not TOML. For reports about an input that failed to parse (e.g. where to write summary.json).
  static std::optional<std::string> peek_string(std::string_view text, const std::vector<Override>& overrides,
                                                std::string_view key);

  /// True if `key` was explicitly given (file or --set). Does not mark the key as used.
  bool given(std::string_view key) const;

  // Typed getters: the given value, else the default. Reading a key that has neither throws InputError
  // "FILE: key 'k': required here but not given" (this is how conditionally required keys are enforced).
  // Reading a key absent from the schema or with the wrong type is a programming error: std::logic_error.
  // Every getter marks the key as used.
  std::int64_t integer(std::string_view key) const;
  double real(std::string_view key) const;
  bool boolean(std::string_view key) const;
  const std::string& string(std::string_view key) const;
  std::vector<double> real_list(std::string_view key) const;

  /// Where the value of `key` comes from: "FILE:LINE", "--set (argument N)", "default", or "FILE" for a key
  /// that has no value.
  std::string where(std::string_view key) const;
  /// Throws InputError "where: key 'k': reason". For a key that holds its default the message starts with
  /// "FILE:" instead of "default:" and ends with " (default value V)", so the user knows what to set.
  [[noreturn]] void fail(std::string_view key, std::string_view reason) const;
  /// Records why `key` does not apply (e.g. "boundary.left.type is 'wall'"); check_all_used() quotes it if
  /// the key was given but never read. Does not mark the key as used.
  void explain_unused(std::string_view key, std::string reason) const;
  /// Throws one InputError listing every key that was given but never read: "where: key 'k': has no effect
  /// with this configuration (reason: ...)" — called after a scene is built so that e.g. a pressure given for
  /// a wall is rejected.
  void check_all_used() const;

  /// All keys that have a value (given or default), as TOML text grouped by section ([domain],
  /// [boundary.left] ...), each line `key = value  # unit, given|default`. Parsing this text again with the
  /// same schema gives the same values (used to store the configuration in checkpoints).
  std::string resolved() const;
  /// The value of `key` (given or default) as TOML text, or "" if it has none. Does not mark the key used.
  std::string value_text(std::string_view key) const;
  const std::string& filename() const;

 private:
  /// Where a value comes from.
  struct Entry {
    Value value;
    enum class Origin { kFile, kOverride, kDefault } origin;
    long line = 0;      // kFile: line in the file (0 = unknown)
    int arg_index = 0;  // kOverride: command-line position
  };

  Config() = default;
  const KeySpec& spec_of(std::string_view key) const;  // std::logic_error if unknown
  const Value& value_of(std::string_view key, KeyType type) const;

  std::string filename_;
  Schema schema_;
  std::map<std::string, Entry, std::less<>> entries_;  // keys that have a value
  mutable std::set<std::string, std::less<>> used_;
  mutable std::map<std::string, std::string, std::less<>> unused_reasons_;
};

}  // namespace bplbm::core
