// Escaping text for the formats the code writes: JSON strings (summary.json), TOML basic strings (the
// resolved configuration) and XML attribute values and character data (the XDMF indexes). One table of the
// characters each format reserves, one loop; UTF-8 passes through unchanged.
#pragma once

#include <string>
#include <string_view>

namespace bplbm::core {

enum class TextSyntax {
  kJson,  // RFC 8259 strings: \" \\ \b \f \n \r \t, other controls as \u00xx (lower-case hex), DEL as is
  kToml,  // TOML 1.0 basic strings: \" \\ \n \r \t, other controls and DEL as \u00XX (upper-case hex)
  kXml,   // & < > " ' as the predefined entities; everything else as is
};

/// `s` with the characters `syntax` reserves replaced by their escapes.
std::string escape(std::string_view s, TextSyntax syntax);

/// escape(s, syntax) between double quotes: a JSON string or a TOML basic string.
std::string quote(std::string_view s, TextSyntax syntax);

/// The inverse of escape(s, TextSyntax::kXml): the five predefined entities become their characters again;
/// any other text, other '&' included, is kept as it is.
std::string xml_unescape(std::string_view s);

}  // namespace bplbm::core
