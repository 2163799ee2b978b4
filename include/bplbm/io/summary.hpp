// summary.json writer (rank 0 only).
#pragma once

#include <concepts>
#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace bplbm::io {

/// Writes `text` to `path` through `path + ".tmp"` and a rename, so readers see the old or the new file,
/// never a partial one. IoError (with the path and the failing operation) on failure.
void write_file_atomically(const std::string& path, const std::string& text);

/// summary.json: one flat JSON object whose keys keep their first insertion order. Numbers are printed
/// with 17 significant digits (round-trip exact), NaN and infinities as null; strings are escaped.
class Summary {
 public:
  /// Setting an existing key replaces its value in place (the key keeps its position).
  void set(const std::string& key, double value);
  void set(const std::string& key, std::int64_t value);
  void set(const std::string& key, const std::string& value);
  void set(const std::string& key, const char* value) { set(key, std::string(value)); }
  void set(const std::string& key, bool value);  // JSON true / false
  /// Any other integer type (int, std::size_t, ...) is stored as std::int64_t.
  template <std::integral T>
  requires(!std::same_as<T, bool> && !std::same_as<T, std::int64_t>) void set(const std::string& key,
                                                                              T value) {
    set(key, static_cast<std::int64_t>(value));
  }
  bool has(const std::string& key) const;
  /// The JSON text write() stores (ends with a newline).
  std::string to_json() const;
  void write(const std::string& path) const;  // IoError on failure; writes tmp then renames

 private:
  using Value = std::variant<double, std::int64_t, std::string, bool>;
  void put(const std::string& key, Value value);
  std::vector<std::pair<std::string, Value>> entries_;
};

}  // namespace bplbm::io
