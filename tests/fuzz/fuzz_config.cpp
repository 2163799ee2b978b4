// libFuzzer harness over the input parser and the schema (tools/fuzz-config builds and runs it): any bytes
// as an input file, with and without one --set override taken from the input's last line. The parser must
// answer every input with a Config or a core::InputError, never a crash, a hang or a sanitizer report.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "bplbm/core/config.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/scenes/schema.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace bplbm;
  const std::string text(reinterpret_cast<const char*>(data), size);
  static const core::Schema& schema = scenes::input_schema();
  std::vector<core::Override> overrides;
  const std::size_t last = text.rfind('\n');
  if (last != std::string::npos && last + 1 < text.size()) {
    try {
      overrides.push_back(core::parse_set_argument(std::string_view(text).substr(last + 1), 1));
    } catch (const core::InputError&) {
    }
  }
  for (const auto& o : {std::vector<core::Override>{}, overrides}) {
    try {
      const core::Config cfg = core::Config::parse(text, "fuzz.cfg", schema, o);
      (void)cfg.resolved();
    } catch (const core::InputError&) {
    }
    (void)core::Config::peek_string(text, o, "output.dir");
  }
  return 0;
}
