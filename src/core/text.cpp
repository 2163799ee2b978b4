// JSON, TOML and XML escaping (see text.hpp).
#include "bplbm/core/text.hpp"

#include <cstdio>

namespace bplbm::core {
namespace {

/// A reserved character and its escape in each syntax (nullptr: the syntax keeps it, or writes it as \u).
struct Escape {
  char c;
  const char* json;
  const char* toml;
  const char* xml;
};

constexpr Escape kEscapes[] = {
    {'"', "\\\"", "\\\"", "&quot;"}, {'\\', "\\\\", "\\\\", nullptr},    {'\b', "\\b", nullptr, nullptr},
    {'\f', "\\f", nullptr, nullptr}, {'\n', "\\n", "\\n", nullptr},      {'\r', "\\r", "\\r", nullptr},
    {'\t', "\\t", "\\t", nullptr},   {'&', nullptr, nullptr, "&amp;"},   {'<', nullptr, nullptr, "&lt;"},
    {'>', nullptr, nullptr, "&gt;"}, {'\'', nullptr, nullptr, "&apos;"},
};

const char* named_escape(char c, TextSyntax syntax) {
  for (const Escape& e : kEscapes)
    if (e.c == c) return syntax == TextSyntax::kJson ? e.json : syntax == TextSyntax::kToml ? e.toml : e.xml;
  return nullptr;
}

/// Whether `syntax` writes `u` (which has no named escape) as \uXXXX.
bool needs_unicode_escape(unsigned char u, TextSyntax syntax) {
  if (syntax == TextSyntax::kXml) return false;
  return u < 0x20 || (u == 0x7f && syntax == TextSyntax::kToml);
}

}  // namespace

std::string escape(std::string_view s, TextSyntax syntax) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (const char* named = named_escape(c, syntax)) {
      out += named;
    } else if (needs_unicode_escape(u, syntax)) {
      char buf[8];
      std::snprintf(buf, sizeof buf, syntax == TextSyntax::kToml ? "\\u%04X" : "\\u%04x",
                    static_cast<unsigned>(u));
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

std::string quote(std::string_view s, TextSyntax syntax) {
  std::string out(1, '"');
  out += escape(s, syntax);
  out += '"';
  return out;
}

std::string xml_unescape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    const Escape* match = nullptr;
    if (s[i] == '&')
      for (const Escape& e : kEscapes)
        if (e.xml != nullptr && s.substr(i).starts_with(e.xml)) match = &e;
    if (match == nullptr) {
      out += s[i++];
      continue;
    }
    out += match->c;
    i += std::char_traits<char>::length(match->xml);
  }
  return out;
}

}  // namespace bplbm::core
