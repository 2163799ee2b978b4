// Input configuration: schema, TOML parsing, --set overrides and validation (see config.hpp).
//
// toml++ is used as a compiled library; its CMake target defines TOML_HEADER_ONLY=0 (and TOML_SHARED_LIB=1).
#if !defined(TOML_HEADER_ONLY) || TOML_HEADER_ONLY
#error "config.cpp must be compiled against the compiled toml++ library (link tomlplusplus::tomlplusplus)"
#endif

#include "bplbm/core/config.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "bplbm/core/error.hpp"
#include "bplbm/core/text.hpp"

namespace bplbm::core {
namespace {

// ---------------------------------------------------------------------------------------------------------
// Text helpers

/// Shortest text that reads back as `v`, with a compact exponent: 1e9, 1.5e-5, 0.1875.
std::string format_number(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, res.ptr);
  const auto e = s.find('e');
  if (e == std::string::npos) return s;
  std::string mantissa = s.substr(0, e), exponent = s.substr(e + 1);
  std::string sign;
  if (!exponent.empty() && (exponent[0] == '+' || exponent[0] == '-')) {
    if (exponent[0] == '-') sign = "-";
    exponent.erase(0, 1);
  }
  exponent.erase(0, std::min(exponent.find_first_not_of('0'), exponent.size() - 1));
  return mantissa + "e" + sign + exponent;
}

/// A TOML float literal for a finite `v` (always with '.' or an exponent, so it reads back as a float).
std::string format_real_toml(double v) {
  std::string s = format_number(v);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";  // "n": inf, nan
  return s;
}

/// `s` for a one-line message: control characters escaped (\n, \u0001, ...), cut after `max` bytes.
std::string printable(std::string_view s, std::size_t max = 60) {
  bool cut = false;
  if (s.size() > max) {
    std::size_t n = max;
    while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;  // do not split a UTF-8 sequence
    s = s.substr(0, n);
    cut = true;
  }
  std::string out;
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u != 0x7f) {
      out += c;
      continue;
    }
    out += escape(std::string_view(&c, 1), TextSyntax::kToml);  // \n, \u0001, ...
  }
  return cut ? out + "..." : out;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

/// Optimal-string-alignment distance: insertions, deletions, substitutions and adjacent transpositions.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

std::string_view leaf_of(std::string_view name) {
  const auto dot = name.rfind('.');
  return dot == std::string_view::npos ? name : name.substr(dot + 1);
}

std::string_view section_of(std::string_view name) {
  const auto dot = name.rfind('.');
  return dot == std::string_view::npos ? std::string_view{} : name.substr(0, dot);
}

/// " (did you mean 'a'?)" for the candidates closest to `name`: those within a small edit distance, and
/// those with the same leaf name in another section. Empty if nothing is close.
std::string suggestion(std::string_view name, const std::vector<std::string>& candidates) {
  const std::string lname = lower(name), lleaf = lower(leaf_of(name));
  const std::size_t threshold = std::max<std::size_t>(1, std::min<std::size_t>(3, name.size() / 4));
  std::size_t best = threshold + 1;
  std::vector<std::string> close;
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(lname, lower(c));
    if (d < best) {
      best = d;
      close.clear();
    }
    if (d == best) close.push_back(c);
  }
  for (const auto& c : candidates) {
    if (lower(leaf_of(c)) == lleaf && std::find(close.begin(), close.end(), c) == close.end())
      close.push_back(c);
  }
  if (close.empty()) return {};
  if (close.size() > 3) close.resize(3);
  std::string out = " (did you mean ";
  for (std::size_t i = 0; i < close.size(); ++i) {
    if (i > 0) out += i + 1 == close.size() ? " or " : ", ";
    out += "'" + close[i] + "'";
  }
  return out + "?)";
}

bool is_bare_key(std::string_view s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

/// True if `name` is a dotted sequence of bare keys ("boundary.left.type").
bool is_dotted_bare_key(std::string_view name) {
  std::size_t start = 0;
  while (true) {
    const auto dot = name.find('.', start);
    if (!is_bare_key(name.substr(start, dot - start))) return false;
    if (dot == std::string_view::npos) return true;
    start = dot + 1;
  }
}

/// One key segment as written in dotted names: bare if possible, else quoted.
std::string display_segment(std::string_view seg) {
  return is_bare_key(seg) ? std::string(seg) : quote(seg, TextSyntax::kToml);
}

std::string join_key(std::string_view prefix, std::string_view segment) {
  return prefix.empty() ? std::string(segment) : std::string(prefix) + "." + std::string(segment);
}

/// Finds the first NUL byte or invalid UTF-8 sequence; returns the reason and sets `line` (1-based).
std::optional<std::string> binary_problem(std::string_view text, long& line) {
  line = 1;
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') ++line;
    if (c == 0) return "binary file (contains a NUL byte); expected a TOML text file";
    if (c < 0x80) {
      ++i;
      continue;
    }
    // Multi-byte sequence: lead byte gives the length and the lowest code point allowed (no overlongs).
    std::size_t len = 0;
    std::uint32_t cp = 0, min_cp = 0;
    if ((c & 0xE0) == 0xC0) {
      len = 2;
      cp = c & 0x1Fu;
      min_cp = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
      len = 3;
      cp = c & 0x0Fu;
      min_cp = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
      len = 4;
      cp = c & 0x07u;
      min_cp = 0x10000;
    }
    bool ok = len > 0 && i + len <= text.size();
    for (std::size_t k = 1; ok && k < len; ++k) {
      const auto cc = static_cast<unsigned char>(text[i + k]);
      ok = (cc & 0xC0) == 0x80;
      cp = (cp << 6) | (cc & 0x3F);
    }
    ok = ok && cp >= min_cp && cp <= 0x10FFFF && !(cp >= 0xD800 && cp <= 0xDFFF);
    if (!ok) return "binary file or not UTF-8 text (invalid UTF-8 byte sequence); expected a TOML text file";
    i += len;
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------------------
// Types, ranges and value conversion

std::string type_name(KeyType t) {
  switch (t) {
    case KeyType::kInteger:
      return "an integer";
    case KeyType::kReal:
      return "a real number";
    case KeyType::kBoolean:
      return "a boolean (true or false)";
    case KeyType::kString:
      return "a string";
    case KeyType::kRealList:
      return "a list of real numbers, e.g. [1.0, 2.0]";
  }
  return "?";
}

std::string short_type_name(KeyType t) {
  switch (t) {
    case KeyType::kInteger:
      return "integer";
    case KeyType::kReal:
      return "real";
    case KeyType::kBoolean:
      return "boolean";
    case KeyType::kString:
      return "string";
    case KeyType::kRealList:
      return "real list";
  }
  return "?";
}

bool has_min(const KeySpec& s) { return s.min > -std::numeric_limits<double>::infinity(); }
bool has_max(const KeySpec& s) { return s.max < std::numeric_limits<double>::infinity(); }

/// "[1, 1e9]", "(0, 1]", ">= 1", "< 2", or "" if unbounded.
std::string range_text(const KeySpec& s) {
  if (has_min(s) && has_max(s))
    return std::string(s.min_exclusive ? "(" : "[") + format_number(s.min) + ", " + format_number(s.max) +
           (s.max_exclusive ? ")" : "]");
  if (has_min(s)) return std::string(s.min_exclusive ? "> " : ">= ") + format_number(s.min);
  if (has_max(s)) return std::string(s.max_exclusive ? "< " : "<= ") + format_number(s.max);
  return {};
}

bool in_range(const KeySpec& s, double v) {
  if (v < s.min || (s.min_exclusive && v == s.min)) return false;
  if (v > s.max || (s.max_exclusive && v == s.max)) return false;
  return true;
}

/// "must be in [1, 1e9], got 0" or "must be > 0, got 0".
std::string range_error(const KeySpec& s, const std::string& shown) {
  const std::string r = range_text(s);
  return (has_min(s) && has_max(s) ? "must be in " : "must be ") + r + ", got " + shown;
}

/// "the integer 64", "the real number 64.0", "a table", ... for type errors.
std::string describe(const toml::node& node) {
  if (auto v = node.as_integer()) return "the integer " + std::to_string(v->get());
  if (auto v = node.as_floating_point()) return "the real number " + format_real_toml(v->get());
  if (auto v = node.as_boolean()) return std::string("the boolean ") + (v->get() ? "true" : "false");
  if (auto v = node.as_string()) return "the string '" + printable(v->get()) + "'";
  if (node.is_array_of_tables()) return "an array of tables";
  if (node.is_array()) return "an array";
  if (node.is_table()) return "a table";
  return "a date/time";
}

/// The result of converting one value: a value, or the reason it was rejected.
struct Converted {
  std::optional<Value> value;
  std::string error;
};

Converted reject(std::string reason) { return {std::nullopt, std::move(reason)}; }

Converted check_string(std::string s, const KeySpec& spec) {
  if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), s) == spec.choices.end()) {
    std::string list;
    for (std::size_t i = 0; i < spec.choices.size(); ++i) list += (i ? ", '" : "'") + spec.choices[i] + "'";
    return reject("must be one of " + list + "; got '" + printable(s) + "'" + suggestion(s, spec.choices));
  }
  return {Value(std::move(s)), {}};
}

/// Checks a TOML value against `spec` and converts it.
Converted convert(const toml::node& node, const KeySpec& spec) {
  const std::string expected = "expected " + type_name(spec.type) + ", got " + describe(node);
  switch (spec.type) {
    case KeyType::kInteger: {
      if (auto v = node.as_integer()) {
        if (!in_range(spec, static_cast<double>(v->get())))
          return reject(range_error(spec, std::to_string(v->get())));
        return {Value(v->get()), {}};
      }
      if (auto v = node.as_floating_point();
          v && std::isfinite(v->get()) && v->get() == std::trunc(v->get()) && std::abs(v->get()) < 1e18) {
        return reject(expected + " (write " + std::to_string(static_cast<std::int64_t>(v->get())) +
                      " without a decimal point)");
      }
      return reject(expected);
    }
    case KeyType::kReal: {
      double x;
      if (auto v = node.as_integer())
        x = static_cast<double>(v->get());
      else if (auto f = node.as_floating_point())
        x = f->get();
      else
        return reject(expected);
      if (!std::isfinite(x)) return reject("not a finite number, got " + format_number(x));
      if (!in_range(spec, x)) return reject(range_error(spec, format_number(x)));
      return {Value(x), {}};
    }
    case KeyType::kBoolean:
      if (auto v = node.as_boolean()) return {Value(v->get()), {}};
      return reject(expected);
    case KeyType::kString:
      if (auto v = node.as_string()) return check_string(v->get(), spec);
      return reject(expected);
    case KeyType::kRealList: {
      const toml::array* arr = node.as_array();
      if (!arr || node.is_array_of_tables()) return reject(expected);
      std::vector<double> out;
      for (std::size_t i = 0; i < arr->size(); ++i) {
        const toml::node& el = *arr->get(i);
        const std::string pos = "element " + std::to_string(i + 1);
        double x;
        if (auto v = el.as_integer())
          x = static_cast<double>(v->get());
        else if (auto f = el.as_floating_point())
          x = f->get();
        else
          return reject(pos + ": expected a real number, got " + describe(el));
        if (!std::isfinite(x)) return reject(pos + " is not a finite number, got " + format_number(x));
        if (!in_range(spec, x)) return reject(pos + " " + range_error(spec, format_number(x)));
        out.push_back(x);
      }
      return {Value(std::move(out)), {}};
    }
  }
  return reject("unsupported key type");
}

/// toml++ error descriptions read "Error while parsing X: reason"; returns just the reason.
std::string_view short_description(std::string_view desc) {
  if (desc.starts_with("Error while parsing ")) {
    const auto colon = desc.find(": ");
    if (colon != std::string_view::npos) return desc.substr(colon + 2);
  }
  return desc;
}

/// Converts the TOML value text `text` (a default, or a --set value of a non-string key).
Converted convert_text(std::string_view text, const KeySpec& spec) {
  const std::string expected = "expected " + type_name(spec.type) + ", got '" + printable(text) + "'";
  if (text.find_first_of("\r\n") != std::string_view::npos)
    return reject(expected + " (not a one-line value)");
  try {
    const std::string doc = "v = " + std::string(text);
    const toml::table t = toml::parse(doc, std::string_view("value"));
    const toml::node* v = t.get("v");
    if (t.size() != 1 || !v) return reject(expected + " (not a single TOML value)");
    return convert(*v, spec);
  } catch (const toml::parse_error& e) {
    return reject(expected +
                  " (not a valid TOML value: " + printable(short_description(e.description()), 120) + ")");
  }
}

/// Converts the raw --set text of a string key: one pair of surrounding quotes is removed.
Converted convert_raw_string(std::string_view text, const KeySpec& spec) {
  if (text.size() >= 2 && (text.front() == '"' || text.front() == '\'') && text.back() == text.front())
    text = text.substr(1, text.size() - 2);
  return check_string(std::string(text), spec);
}

/// The TOML text of a value (reads back as the same value).
std::string to_toml(const Value& v) {
  struct Visitor {
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return format_real_toml(d); }
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(const std::string& s) const { return quote(s, TextSyntax::kToml); }
    std::string operator()(const std::vector<double>& l) const {
      std::string out = "[";
      for (std::size_t i = 0; i < l.size(); ++i) out += (i ? ", " : "") + format_real_toml(l[i]);
      return out + "]";
    }
  };
  return std::visit(Visitor{}, v);
}

// ---------------------------------------------------------------------------------------------------------
// Diagnostics

/// Collects the problems of one parse and throws them together, file diagnostics first (by line), then those
/// of the whole file, then those of --set arguments (by argument position).
class Diagnostics {
 public:
  explicit Diagnostics(std::string filename) : filename_(std::move(filename)) {}

  void at_line(long line, std::string_view key, std::string_view reason) {
    if (line <= 0) return at_file(key, reason);
    add(0, line, filename_ + ":" + std::to_string(line), key, reason);
  }
  void at_file(std::string_view key, std::string_view reason) { add(1, 0, filename_, key, reason); }
  void at_override(int arg_index, std::string_view key, std::string_view reason) {
    add(2, arg_index, "--set (argument " + std::to_string(arg_index) + ")", key, reason);
  }

  void throw_if_any() {
    if (items_.empty()) return;
    std::stable_sort(items_.begin(), items_.end(), [](const Item& a, const Item& b) {
      return std::tie(a.group, a.order) < std::tie(b.group, b.order);
    });
    std::string msg;
    for (const auto& it : items_) msg += (msg.empty() ? "" : "\n") + it.text;
    throw InputError(msg);
  }

 private:
  struct Item {
    int group;
    long order;
    std::string text;
  };
  void add(int group, long order, const std::string& where, std::string_view key, std::string_view reason) {
    std::string text = where + ": ";
    if (!key.empty()) text += "key '" + std::string(key) + "': ";
    items_.push_back({group, order, text + std::string(reason)});
  }

  std::string filename_;
  std::vector<Item> items_;
};

// ---------------------------------------------------------------------------------------------------------
// Locating syntax errors (best effort: toml++ stops at the first error and gives only its position)

std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    auto nl = text.find('\n', start);
    if (nl == std::string_view::npos) nl = text.size();
    std::string_view l = text.substr(start, nl - start);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    lines.push_back(l);
    start = nl + 1;
  }
  return lines;
}

/// Normalises a dotted key as written ("a . \"b\"") to display form ("a.b"); empty if it looks malformed.
std::string normalise_written_key(std::string_view written) {
  std::string out;
  std::size_t i = 0;
  while (true) {
    while (i < written.size() && (written[i] == ' ' || written[i] == '\t')) ++i;
    std::string seg;
    if (i < written.size() && (written[i] == '"' || written[i] == '\'')) {
      const char q = written[i];
      const auto end = written.find(q, i + 1);
      if (end == std::string_view::npos) return {};
      seg = written.substr(i + 1, end - i - 1);
      i = end + 1;
    } else {
      const auto end = std::min(written.find('.', i), written.size());
      seg = trim(written.substr(i, end - i));
      if (!is_bare_key(seg)) return {};
      i = end;
    }
    out = join_key(out, display_segment(seg));
    while (i < written.size() && (written[i] == ' ' || written[i] == '\t')) ++i;
    if (i >= written.size()) return out;
    if (written[i] != '.') return {};
    ++i;
  }
}

/// The name inside a table header line "[a.b]" or "[[a.b]]"; empty if `line` is not a header.
std::string header_name(std::string_view line) {
  line = trim(line);
  if (!line.starts_with('[')) return {};
  const std::size_t open = line.starts_with("[[") ? 2 : 1;
  const auto close = line.find(']', open);
  if (close == std::string_view::npos) return {};
  return normalise_written_key(line.substr(open, close - open));
}

/// The full name of the key or table defined on `line` (1-based), taking the table header in effect there
/// into account; empty if the line does not start with a key or header. Sets `is_header`.
std::string key_at_line(const std::vector<std::string_view>& lines, long line, bool& is_header) {
  is_header = false;
  if (line <= 0 || static_cast<std::size_t>(line) > lines.size()) return {};
  std::string section;
  for (long i = 0; i + 1 < line; ++i)
    if (std::string h = header_name(lines[i]); !h.empty()) section = h;
  const std::string_view l = trim(lines[line - 1]);
  if (l.starts_with('[')) {
    is_header = true;
    return header_name(l);
  }
  const auto eq = l.find('=');
  if (eq == std::string_view::npos) return {};
  const std::string key = normalise_written_key(l.substr(0, eq));
  return key.empty() ? key : join_key(section, key);
}

/// The line where `name` (display form, bare segments only) was first defined in the first `upto - 1`
/// lines, or where a non-table on its path was defined; 0 if unknown.
long first_definition(const std::vector<std::string_view>& lines, long upto, std::string_view name) {
  std::string prefix;
  for (long i = 0; i + 1 < upto; ++i) (prefix += lines[i]) += '\n';
  try {
    const toml::table root = toml::parse(prefix);
    const toml::table* tbl = &root;
    std::size_t start = 0;
    while (tbl) {
      const auto dot = name.find('.', start);
      const std::string seg(name.substr(start, dot - start));
      auto it = tbl->find(seg);
      if (it == tbl->end()) return 0;
      if (dot == std::string_view::npos || !(it->second.is_table() || it->second.is_array_of_tables()))
        return static_cast<long>(it->first.source().begin.line);
      if (auto arr = it->second.as_array())
        tbl = arr->empty() ? nullptr : arr->back().as_table();
      else
        tbl = it->second.as_table();
      start = dot + 1;
    }
  } catch (const toml::parse_error&) {
  }
  return 0;
}

/// Reports a toml++ parse error of the input file.
void report_parse_error(const toml::parse_error& e, std::string_view text, Diagnostics& diag) {
  const long line = static_cast<long>(e.source().begin.line);
  const auto lines = split_lines(text);
  bool is_header = false;
  const std::string key = key_at_line(lines, line, is_header);
  const std::string_view desc = e.description();
  if (desc.find("cannot redefine existing") != std::string_view::npos) {
    const long first = key.empty() ? 0 : first_definition(lines, line, key);
    std::string reason = is_header ? "duplicate table" : "duplicate key";
    reason += first > 0 ? " (first defined at line " + std::to_string(first) + ")"
                        : " (" + printable(short_description(desc), 120) + ")";
    diag.at_line(line, key, reason);
    return;
  }
  std::string d = printable(desc, 160);
  if (!d.empty() && d[0] >= 'A' && d[0] <= 'Z') d[0] = static_cast<char>(d[0] - 'A' + 'a');
  diag.at_line(line, key, "invalid TOML syntax: " + d);
}

}  // namespace

// -----------------------------------------------------------------------------------------------------------
// Schema

Schema& Schema::add(KeySpec spec) {
  const std::string where = "Schema::add: key '" + spec.name + "': ";
  if (!is_dotted_bare_key(spec.name))
    throw std::logic_error(where + "malformed name (dotted bare TOML keys: letters, digits, '_', '-')");
  if (index_.count(spec.name)) throw std::logic_error(where + "defined twice");
  if (sections_.count(spec.name)) throw std::logic_error(where + "is already a section of another key");
  for (auto s = section_of(spec.name); !s.empty(); s = section_of(s))
    if (index_.count(s)) throw std::logic_error(where + "its section '" + std::string(s) + "' is a key");
  if (std::isnan(spec.min) || std::isnan(spec.max) || spec.min > spec.max ||
      (spec.min == spec.max && (spec.min_exclusive || spec.max_exclusive)))
    throw std::logic_error(where + "empty range");
  if (!spec.choices.empty() && spec.type != KeyType::kString)
    throw std::logic_error(where + "choices are only allowed for string keys");
  if (spec.required && !spec.default_text.empty())
    throw std::logic_error(where + "a required key cannot have a default");

  std::optional<Value> def;
  if (!spec.default_text.empty()) {
    Converted c = convert_text(spec.default_text, spec);
    if (!c.value) throw std::logic_error(where + "invalid default " + spec.default_text + ": " + c.error);
    def = std::move(c.value);
  }
  for (auto s = section_of(spec.name); !s.empty(); s = section_of(s)) sections_.emplace(s);
  index_.emplace(spec.name, keys_.size());
  keys_.push_back(std::move(spec));
  defaults_.push_back(std::move(def));
  return *this;
}

const KeySpec* Schema::find(std::string_view name) const {
  const auto it = index_.find(name);
  return it == index_.end() ? nullptr : &keys_[it->second];
}

const std::vector<KeySpec>& Schema::keys() const { return keys_; }

bool Schema::is_section(std::string_view name) const { return sections_.find(name) != sections_.end(); }

const Value* Schema::default_value(std::string_view name) const {
  const auto it = index_.find(name);
  if (it == index_.end() || !defaults_[it->second]) return nullptr;
  return &*defaults_[it->second];
}

std::string Schema::markdown_table() const {
  const auto cell = [](std::string_view s) {
    std::string out;
    for (const char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
  };
  std::string out =
      "| key | type | unit | default | range / choices | description |\n"
      "|---|---|---|---|---|---|\n";
  for (const auto& k : keys_) {
    std::string def = k.required               ? "required"
                      : k.default_text.empty() ? "(none)"
                                               : "`" + k.default_text + "`";
    std::string range;
    if (k.type == KeyType::kString) {
      for (std::size_t i = 0; i < k.choices.size(); ++i) range += (i ? ", `" : "`") + k.choices[i] + "`";
    } else if (k.type != KeyType::kBoolean) {
      range = range_text(k);
    }
    out += "| `" + k.name + "` | " + short_type_name(k.type) + " | " + cell(k.unit) + " | " + cell(def) +
           " | " + cell(range) + " | " + cell(k.doc) + " |\n";
  }
  return out;
}

// -----------------------------------------------------------------------------------------------------------
// --set arguments

Override parse_set_argument(std::string_view arg, int arg_index) {
  const std::string where = "--set (argument " + std::to_string(arg_index) + "): ";
  const auto eq = arg.find('=');
  if (eq == std::string_view::npos)
    throw InputError(where + "malformed --set '" + printable(arg) + "': expected section.key=value (no '=')");
  const std::string_view key = trim(arg.substr(0, eq)), value = trim(arg.substr(eq + 1));
  if (key.empty())
    throw InputError(where + "malformed --set '" + printable(arg) +
                     "': expected section.key=value (empty key)");
  if (!is_dotted_bare_key(key))
    throw InputError(where + "key '" + printable(key) +
                     "': malformed key, expected section.key made of letters, digits, '_' and '-'");
  if (value.empty()) throw InputError(where + "key '" + std::string(key) + "': empty value after '='");
  return Override{std::string(key), std::string(value), arg_index};
}

// -----------------------------------------------------------------------------------------------------------
// Config

namespace {

/// Checks the tables of a parsed input file against the schema, recursively.
class FileWalker {
 public:
  FileWalker(const Schema& schema, Diagnostics& diag) : schema_(schema), diag_(diag) {
    for (const auto& k : schema.keys()) {
      keys_.push_back(k.name);
      for (auto s = section_of(k.name); !s.empty(); s = section_of(s))
        if (std::find(sections_.begin(), sections_.end(), s) == sections_.end()) sections_.emplace_back(s);
    }
  }

  /// Valid values found: name -> (value, line).
  std::vector<std::tuple<std::string, Value, long>> values;
  /// Schema keys found, valid or not.
  std::set<std::string> mentioned;

  void walk(const toml::table& tbl, const std::string& prefix) {
    for (auto&& [k, node] : tbl) {
      const std::string name = join_key(prefix, display_segment(k.str()));
      long line = static_cast<long>(k.source().begin.line);
      if (line <= 0) line = static_cast<long>(node.source().begin.line);
      if (const KeySpec* spec = schema_.find(name)) {
        mentioned.insert(name);
        Converted c = convert(node, *spec);
        if (c.value)
          values.emplace_back(name, std::move(*c.value), line);
        else
          diag_.at_line(line, name, c.error);
      } else if (schema_.is_section(name)) {
        if (auto t = node.as_table())
          walk(*t, name);
        else if (node.is_array_of_tables())
          diag_.at_line(line, name,
                        "must be a table [" + name + "], not an array of tables [[" + name + "]]");
        else
          diag_.at_line(line, name, "expected a table (section [" + name + "]), got " + describe(node));
      } else if (node.is_table() || node.is_array_of_tables()) {
        diag_.at_line(line, name,
                      "unknown key: [" + name + "] is not a known section" + suggestion(name, sections_));
      } else {
        diag_.at_line(line, name, "unknown key" + suggestion(name, keys_));
      }
    }
  }

 private:
  const Schema& schema_;
  Diagnostics& diag_;
  std::vector<std::string> keys_, sections_;
};

}  // namespace

std::optional<std::string> Config::peek_string(std::string_view text, const std::vector<Override>& overrides,
                                               std::string_view key) {
  for (auto o = overrides.rbegin(); o != overrides.rend(); ++o) {
    if (o->key != key) continue;
    std::string_view v = o->value;
    if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'') && v.back() == v.front())
      v = v.substr(1, v.size() - 2);
    return std::string(v);
  }
  long line = 0;
  if (binary_problem(text, line)) return std::nullopt;
  try {
    const toml::table root = toml::parse(text, std::string_view("input"));
    if (const auto value = root.at_path(key).value<std::string>()) return *value;
  } catch (const toml::parse_error&) {
  }
  return std::nullopt;
}

Config Config::parse(std::string_view text, const std::string& filename, const Schema& schema,
                     const std::vector<Override>& overrides) {
  Config cfg;
  cfg.filename_ = filename;
  cfg.schema_ = schema;
  Diagnostics diag(filename);

  // The file.
  bool file_ok = false;
  std::set<std::string> mentioned;  // schema keys given, valid or not
  long bad_line = 0;
  if (auto problem = binary_problem(text, bad_line)) {
    diag.at_line(bad_line, {}, *problem);
  } else {
    try {
      const toml::table root = toml::parse(text, std::string_view(filename));
      if (root.empty()) {
        diag.at_file({}, "input file is empty");
      } else {
        FileWalker walker(schema, diag);
        walker.walk(root, "");
        for (auto& [name, value, line] : walker.values)
          cfg.entries_[name] = Entry{std::move(value), Entry::Origin::kFile, line, 0};
        mentioned = std::move(walker.mentioned);
        file_ok = true;
      }
    } catch (const toml::parse_error& e) {
      report_parse_error(e, text, diag);
    }
  }

  // The overrides, in order: a later one wins.
  std::vector<std::string> key_names;
  for (const auto& k : schema.keys()) key_names.push_back(k.name);
  for (const auto& o : overrides) {
    const KeySpec* spec = schema.find(o.key);
    const std::string key = printable(o.key);
    if (!spec) {
      if (schema.is_section(o.key))
        diag.at_override(o.arg_index, key, "is a section, not a key");
      else
        diag.at_override(o.arg_index, key, "unknown key" + suggestion(o.key, key_names));
      continue;
    }
    mentioned.insert(o.key);
    if (long line = 0; binary_problem(o.value, line)) {
      diag.at_override(o.arg_index, key, "value is not UTF-8 text (or contains a NUL byte)");
      continue;
    }
    Converted c =
        spec->type == KeyType::kString ? convert_raw_string(o.value, *spec) : convert_text(o.value, *spec);
    if (c.value)
      cfg.entries_[o.key] = Entry{std::move(*c.value), Entry::Origin::kOverride, 0, o.arg_index};
    else
      diag.at_override(o.arg_index, key, c.error);
  }

  // Required keys (only meaningful once the file could be read) and defaults.
  for (const auto& k : schema.keys()) {
    if (cfg.entries_.count(k.name)) continue;
    if (k.required && file_ok && !mentioned.count(k.name))
      diag.at_file(k.name, "required but not given (set it in the file or with --set)");
    if (const Value* def = schema.default_value(k.name))
      cfg.entries_[k.name] = Entry{*def, Entry::Origin::kDefault, 0, 0};
  }

  diag.throw_if_any();
  return cfg;
}

const KeySpec& Config::spec_of(std::string_view key) const {
  const KeySpec* spec = schema_.find(key);
  if (!spec) throw std::logic_error("Config: key '" + std::string(key) + "' is not in the schema");
  return *spec;
}

const Value& Config::value_of(std::string_view key, KeyType type) const {
  const KeySpec& spec = spec_of(key);
  if (spec.type != type)
    throw std::logic_error("Config: key '" + spec.name + "' is " + short_type_name(spec.type) + ", read as " +
                           short_type_name(type));
  used_.insert(spec.name);
  const auto it = entries_.find(key);
  if (it == entries_.end())
    throw InputError(filename_ + ": key '" + spec.name + "': required here but not given");
  return it->second.value;
}

bool Config::given(std::string_view key) const {
  spec_of(key);
  const auto it = entries_.find(key);
  return it != entries_.end() && it->second.origin != Entry::Origin::kDefault;
}

std::int64_t Config::integer(std::string_view key) const {
  return std::get<std::int64_t>(value_of(key, KeyType::kInteger));
}
double Config::real(std::string_view key) const { return std::get<double>(value_of(key, KeyType::kReal)); }
bool Config::boolean(std::string_view key) const { return std::get<bool>(value_of(key, KeyType::kBoolean)); }
const std::string& Config::string(std::string_view key) const {
  return std::get<std::string>(value_of(key, KeyType::kString));
}
std::vector<double> Config::real_list(std::string_view key) const {
  return std::get<std::vector<double>>(value_of(key, KeyType::kRealList));
}

std::string Config::where(std::string_view key) const {
  spec_of(key);
  const auto it = entries_.find(key);
  if (it == entries_.end()) return filename_;
  const Entry& e = it->second;
  switch (e.origin) {
    case Entry::Origin::kFile:
      return e.line > 0 ? filename_ + ":" + std::to_string(e.line) : filename_;
    case Entry::Origin::kOverride:
      return "--set (argument " + std::to_string(e.arg_index) + ")";
    case Entry::Origin::kDefault:
      return "default";
  }
  return filename_;
}

void Config::fail(std::string_view key, std::string_view reason) const {
  const KeySpec& spec = spec_of(key);
  const auto it = entries_.find(key);
  std::string msg = "key '" + spec.name + "': " + std::string(reason);
  if (it != entries_.end() && it->second.origin == Entry::Origin::kDefault)
    throw InputError(filename_ + ": " + msg + " (default value " + to_toml(it->second.value) + ")");
  throw InputError(where(key) + ": " + msg);
}

void Config::explain_unused(std::string_view key, std::string reason) const {
  unused_reasons_[spec_of(key).name] = std::move(reason);
}

void Config::check_all_used() const {
  Diagnostics diag(filename_);  // file keys by line, then --set arguments by position
  for (const auto& k : schema_.keys()) {
    if (!given(k.name) || used_.count(k.name)) continue;
    const auto r = unused_reasons_.find(k.name);
    const std::string reason =
        "has no effect with this configuration (reason: " +
        (r != unused_reasons_.end() ? r->second : "it is not read for the options chosen") + ")";
    const Entry& e = entries_.find(k.name)->second;
    if (e.origin == Entry::Origin::kOverride)
      diag.at_override(e.arg_index, k.name, reason);
    else
      diag.at_line(e.line, k.name, reason);
  }
  diag.throw_if_any();
}

std::string Config::resolved() const {
  // Sections in order of first appearance in the schema; top-level keys first (before any header).
  std::vector<std::string> sections{""};
  for (const auto& k : schema_.keys()) {
    const std::string s(section_of(k.name));
    if (std::find(sections.begin(), sections.end(), s) == sections.end()) sections.push_back(s);
  }
  std::string out = "# Resolved configuration of " + printable(filename_, 200) + "\n";
  for (const auto& s : sections) {
    std::string block;
    for (const auto& k : schema_.keys()) {
      if (section_of(k.name) != s) continue;
      const auto it = entries_.find(k.name);
      if (it == entries_.end()) continue;
      const bool is_default = it->second.origin == Entry::Origin::kDefault;
      block += std::string(leaf_of(k.name)) + " = " + to_toml(it->second.value) + "  # " +
               (k.unit.empty() ? "" : k.unit + ", ") + (is_default ? "default" : "given") + "\n";
    }
    if (block.empty()) continue;
    if (!s.empty()) out += "\n[" + s + "]\n";
    out += block;
  }
  return out;
}

std::string Config::value_text(std::string_view key) const {
  const auto it = entries_.find(key);
  return it == entries_.end() ? std::string() : to_toml(it->second.value);
}

const std::string& Config::filename() const { return filename_; }

}  // namespace bplbm::core
