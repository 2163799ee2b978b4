// Name tables of the models chosen by name from the input (collision operator, B weighting, contact law,
// bond law, interior rule, boundary type): one constexpr array of {name, value, help} next to each model,
// from which the schema's choices (names_of), the parser (value_of) and the print-out (name_of) all come.
// Header only; no allocation except in names_of(), describe() and value_of()'s error.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace bplbm::core {

/// One row of a name table: the name used in input files and print-outs, the value it selects and a
/// one-line help text.
template <class Value>
struct NamedValue {
  const char* name;
  Value value;
  const char* help;
};

/// A model family's names, in the order the schema lists them.
template <class Value, std::size_t N>
using NameTable = std::array<NamedValue<Value>, N>;

/// The value named `name`, or nothing.
template <class Value, std::size_t N>
constexpr std::optional<Value> find_by_name(const NameTable<Value, N>& table, std::string_view name) {
  for (const NamedValue<Value>& row : table)
    if (name == row.name) return row.value;
  return std::nullopt;
}

/// The name of `value` ("?" if the table lacks it).
template <class Value, std::size_t N>
constexpr const char* name_of(const NameTable<Value, N>& table, Value value) {
  for (const NamedValue<Value>& row : table)
    if (row.value == value) return row.name;
  return "?";
}

/// The names in table order (a schema key's choices).
template <class Value, std::size_t N>
std::vector<std::string> names_of(const NameTable<Value, N>& table) {
  std::vector<std::string> names;
  names.reserve(N);
  for (const NamedValue<Value>& row : table) names.emplace_back(row.name);
  return names;
}

/// "name (help)" for every row, joined by `separator`: "a (help a), b (help b)".
template <class Value, std::size_t N>
std::string describe(const NameTable<Value, N>& table, std::string_view separator = ", ") {
  std::string text;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) text += separator;
    text += std::string(table[i].name) + " (" + table[i].help + ")";
  }
  return text;
}

/// The value named `name`; throws std::invalid_argument "unknown <what> '<name>' (known: a, b)" otherwise.
template <class Value, std::size_t N>
Value value_of(const NameTable<Value, N>& table, const std::string& name, const char* what) {
  if (const std::optional<Value> v = find_by_name(table, name)) return *v;
  std::string known;
  for (std::size_t i = 0; i < N; ++i) known += (i ? ", " : "") + std::string(table[i].name);
  throw std::invalid_argument("unknown " + std::string(what) + " '" + name + "' (known: " + known + ")");
}

/// True if the names of a table are unique (for static_assert next to the table).
template <class Value, std::size_t N>
constexpr bool names_are_unique(const NameTable<Value, N>& table) {
  for (std::size_t i = 0; i < N; ++i)
    for (std::size_t j = i + 1; j < N; ++j)
      if (std::string_view(table[i].name) == table[j].name) return false;
  return true;
}

}  // namespace bplbm::core
