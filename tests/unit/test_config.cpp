// Unit tests of the input configuration (include/bplbm/core/config.hpp). Serial; no MPI.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "bplbm/core/config.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/core/text.hpp"

namespace bplbm::core {
namespace {

// A schema like the solver's, with every key type and kind of check.
Schema test_schema() {
  Schema s;
  s.add({.name = "title", .type = KeyType::kString, .unit = "", .doc = "Run title", .default_text = "\"\""});
  s.add({.name = "domain.nx",
         .type = KeyType::kInteger,
         .unit = "cells",
         .doc = "Cells in x",
         .default_text = "64",
         .min = 1,
         .max = 1e9});
  s.add({.name = "domain.ny",
         .type = KeyType::kInteger,
         .unit = "cells",
         .doc = "Cells in y",
         .default_text = "32",
         .min = 1,
         .max = 1e9});
  s.add({.name = "fluid.viscosity",
         .type = KeyType::kReal,
         .unit = "m^2/s",
         .doc = "Kinematic viscosity",
         .required = true,
         .min = 0,
         .min_exclusive = true});
  s.add({.name = "fluid.density",
         .type = KeyType::kReal,
         .unit = "kg/m^3",
         .doc = "Density",
         .default_text = "1000.0",
         .min = 0,
         .min_exclusive = true});
  s.add({.name = "collision.model",
         .type = KeyType::kString,
         .unit = "",
         .doc = "Collision operator",
         .default_text = "\"trt\"",
         .choices = {"bgk", "trt"}});
  s.add({.name = "output.enabled",
         .type = KeyType::kBoolean,
         .unit = "-",
         .doc = "Write output",
         .default_text = "true"});
  s.add({.name = "output.prefix",
         .type = KeyType::kString,
         .unit = "",
         .doc = "File prefix",
         .default_text = "\"run\""});
  s.add({.name = "boundary.left.type",
         .type = KeyType::kString,
         .unit = "",
         .doc = "Left boundary",
         .default_text = "\"wall\"",
         .choices = {"wall", "pressure", "velocity"}});
  s.add({.name = "boundary.left.pressure", .type = KeyType::kReal, .unit = "Pa", .doc = "Left pressure"});
  s.add({.name = "probe.position",
         .type = KeyType::kRealList,
         .unit = "m",
         .doc = "Probe position",
         .default_text = "[0.5, 0.25]",
         .min = 0});
  s.add({.name = "time.frequencies",
         .type = KeyType::kRealList,
         .unit = "Hz",
         .doc = "Frequencies",
         .min = 0,
         .min_exclusive = true});
  return s;
}

const std::string kMinimal = "[fluid]\nviscosity = 1e-6\n";

Config parse(std::string_view text, const std::vector<Override>& overrides = {}) {
  return Config::parse(text, "in.cfg", test_schema(), overrides);
}

// The message of the InputError thrown by `f`; fails the test if none is thrown.
std::string input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    EXPECT_EQ(e.code(), ExitCode::kInvalidInput);
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return {};
}

std::string parse_error(std::string_view text, const std::vector<Override>& overrides = {}) {
  return input_error([&] { parse(text, overrides); });
}

std::size_t count_lines(const std::string& s) {
  return s.empty() ? 0 : std::count(s.begin(), s.end(), '\n') + 1;
}

TEST(Config, ReadsValuesAndDefaults) {
  const Config cfg = parse(
      "title = \"demo\"\n"
      "[domain]\n"
      "nx = 128  # comment\n"
      "[fluid]\n"
      "viscosity = 1.5e-6\n"
      "[collision]\n"
      "model = \"bgk\"\n"
      "[output]\n"
      "enabled = false\n"
      "[boundary.left]\n"
      "type = \"pressure\"\n"
      "pressure = 101325\n"
      "[time]\n"
      "frequencies = [20e3, 40e3]\n");
  EXPECT_EQ(cfg.filename(), "in.cfg");
  EXPECT_EQ(cfg.string("title"), "demo");
  EXPECT_EQ(cfg.integer("domain.nx"), 128);
  EXPECT_EQ(cfg.integer("domain.ny"), 32);  // default
  EXPECT_DOUBLE_EQ(cfg.real("fluid.viscosity"), 1.5e-6);
  EXPECT_DOUBLE_EQ(cfg.real("fluid.density"), 1000.0);  // default
  EXPECT_EQ(cfg.string("collision.model"), "bgk");
  EXPECT_FALSE(cfg.boolean("output.enabled"));
  EXPECT_EQ(cfg.string("output.prefix"), "run");  // default
  EXPECT_EQ(cfg.string("boundary.left.type"), "pressure");
  EXPECT_DOUBLE_EQ(cfg.real("boundary.left.pressure"), 101325.0);  // integer accepted for a real key
  EXPECT_EQ(cfg.real_list("probe.position"), (std::vector<double>{0.5, 0.25}));
  EXPECT_EQ(cfg.real_list("time.frequencies"), (std::vector<double>{20e3, 40e3}));

  EXPECT_TRUE(cfg.given("domain.nx"));
  EXPECT_FALSE(cfg.given("domain.ny"));
  EXPECT_EQ(cfg.where("domain.nx"), "in.cfg:3");
  EXPECT_EQ(cfg.where("boundary.left.pressure"), "in.cfg:12");
  EXPECT_EQ(cfg.where("domain.ny"), "default");
}

TEST(Config, InlineTablesAndDottedKeys) {
  const Config cfg = parse("domain = { nx = 10 }\nfluid.viscosity = 2e-6\nboundary.left.type = 'velocity'\n");
  EXPECT_EQ(cfg.integer("domain.nx"), 10);
  EXPECT_DOUBLE_EQ(cfg.real("fluid.viscosity"), 2e-6);
  EXPECT_EQ(cfg.string("boundary.left.type"), "velocity");
}

TEST(Config, SetOverridesFileAndLaterSetWins) {
  const std::vector<Override> overrides = {
      parse_set_argument("domain.nx=100", 2),
      parse_set_argument("domain.nx = 200", 4),
      parse_set_argument("fluid.density=998.2", 6),
      parse_set_argument("output.prefix=my run", 8),
      parse_set_argument("title=\"quoted title\"", 10),
      parse_set_argument("collision.model='bgk'", 12),
      parse_set_argument("time.frequencies=[20e3, 40e3]", 14),
      parse_set_argument("output.enabled=false", 16),
  };
  const Config cfg = parse("[domain]\nnx = 50\n" + kMinimal, overrides);
  EXPECT_EQ(cfg.integer("domain.nx"), 200);
  EXPECT_EQ(cfg.where("domain.nx"), "--set (argument 4)");
  EXPECT_DOUBLE_EQ(cfg.real("fluid.density"), 998.2);
  EXPECT_EQ(cfg.string("output.prefix"), "my run");
  EXPECT_EQ(cfg.string("title"), "quoted title");
  EXPECT_EQ(cfg.string("collision.model"), "bgk");
  EXPECT_EQ(cfg.real_list("time.frequencies"), (std::vector<double>{20e3, 40e3}));
  EXPECT_FALSE(cfg.boolean("output.enabled"));
  EXPECT_TRUE(cfg.given("fluid.density"));
  // A required key may come from --set alone.
  const Config only_set = parse("[domain]\nnx = 5\n", {parse_set_argument("fluid.viscosity=1e-3", 3)});
  EXPECT_DOUBLE_EQ(only_set.real("fluid.viscosity"), 1e-3);
}

TEST(Config, ParseSetArgument) {
  const Override o = parse_set_argument("  boundary.left.type =  pressure ", 7);
  EXPECT_EQ(o.key, "boundary.left.type");
  EXPECT_EQ(o.value, "pressure");
  EXPECT_EQ(o.arg_index, 7);
  EXPECT_EQ(parse_set_argument("a.b=c=d", 1).value, "c=d");  // split at the first '='

  std::string msg = input_error([] { parse_set_argument("domain.nx", 3); });
  EXPECT_NE(msg.find("--set (argument 3): "), std::string::npos) << msg;
  EXPECT_NE(msg.find("'domain.nx'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no '='"), std::string::npos) << msg;

  msg = input_error([] { parse_set_argument("=5", 4); });
  EXPECT_NE(msg.find("--set (argument 4): "), std::string::npos) << msg;
  EXPECT_NE(msg.find("empty key"), std::string::npos) << msg;

  msg = input_error([] { parse_set_argument("domain.nx=  ", 5); });
  EXPECT_EQ(msg, "--set (argument 5): key 'domain.nx': empty value after '='");

  msg = input_error([] { parse_set_argument("domain..nx=3", 6); });
  EXPECT_NE(msg.find("--set (argument 6): key 'domain..nx': malformed key"), std::string::npos) << msg;
}

TEST(Config, IntegerKeyRejectsReal) {
  const std::string msg = parse_error("[domain]\nnx = 64.0\n" + kMinimal);
  EXPECT_EQ(
      msg,
      "in.cfg:2: key 'domain.nx': expected an integer, got the real number 64.0 (write 64 without a decimal "
      "point)");
  EXPECT_EQ(
      parse_error(kMinimal, {parse_set_argument("domain.nx=64.0", 2)}),
      "--set (argument 2): key 'domain.nx': expected an integer, got the real number 64.0 (write 64 without "
      "a decimal point)");
}

TEST(Config, RealKeyAcceptsInteger) {
  const Config cfg = parse("[fluid]\nviscosity = 1\n", {parse_set_argument("fluid.density=1000", 2)});
  EXPECT_DOUBLE_EQ(cfg.real("fluid.viscosity"), 1.0);
  EXPECT_DOUBLE_EQ(cfg.real("fluid.density"), 1000.0);
}

TEST(Config, WrongTypes) {
  const std::string msg = parse_error(
      "[domain]\n"
      "nx = \"64\"\n"
      "[fluid]\n"
      "viscosity = true\n"
      "[output]\n"
      "enabled = 1\n"
      "prefix = 3\n"
      "[probe]\n"
      "position = 0.5\n");
  EXPECT_EQ(msg,
            "in.cfg:2: key 'domain.nx': expected an integer, got the string '64'\n"
            "in.cfg:4: key 'fluid.viscosity': expected a real number, got the boolean true\n"
            "in.cfg:6: key 'output.enabled': expected a boolean (true or false), got the integer 1\n"
            "in.cfg:7: key 'output.prefix': expected a string, got the integer 3\n"
            "in.cfg:9: key 'probe.position': expected a list of real numbers, e.g. [1.0, 2.0], got the real "
            "number 0.5");
  EXPECT_EQ(parse_error(kMinimal, {parse_set_argument("output.enabled=yes", 3)})
                .rfind("--set (argument 3): key 'output.enabled': expected a boolean (true or false), got "
                       "'yes' (not a "
                       "valid TOML value",
                       0),
            0u);
}

TEST(Config, NonFiniteRealsRejected) {
  for (const char* v : {"nan", "+nan", "inf", "-inf"}) {
    const std::string msg = parse_error("[fluid]\nviscosity = " + std::string(v) + "\n");
    EXPECT_NE(msg.find("in.cfg:2: key 'fluid.viscosity': not a finite number"), std::string::npos) << msg;
  }
  std::string msg = parse_error(kMinimal + "[probe]\nposition = [1.0, nan]\n");
  EXPECT_NE(msg.find("in.cfg:4: key 'probe.position': element 2 is not a finite number"), std::string::npos)
      << msg;
  msg = parse_error(kMinimal, {parse_set_argument("fluid.density=inf", 2)});
  EXPECT_EQ(msg, "--set (argument 2): key 'fluid.density': not a finite number, got inf");
}

TEST(Config, OutOfRange) {
  const std::string msg = parse_error("[domain]\nnx = 0\nny = 2000000000\n[fluid]\nviscosity = 0.0\n");
  EXPECT_EQ(msg,
            "in.cfg:2: key 'domain.nx': must be in [1, 1e9], got 0\n"
            "in.cfg:3: key 'domain.ny': must be in [1, 1e9], got 2000000000\n"
            "in.cfg:5: key 'fluid.viscosity': must be > 0, got 0");
}

TEST(Config, Choices) {
  const std::string msg = parse_error(kMinimal + "[collision]\nmodel = \"bkg\"\n");
  EXPECT_EQ(msg,
            "in.cfg:4: key 'collision.model': must be one of 'bgk', 'trt'; got 'bkg' (did you mean 'bgk'?)");
  EXPECT_EQ(
      parse_error(kMinimal, {parse_set_argument("boundary.left.type=inlet", 9)}),
      "--set (argument 9): key 'boundary.left.type': must be one of 'wall', 'pressure', 'velocity'; got "
      "'inlet'");
}

TEST(Config, RealList) {
  const Config cfg = parse(kMinimal + "[probe]\nposition = [1, 2.5, 0]\n[time]\nfrequencies = []\n");
  EXPECT_EQ(cfg.real_list("probe.position"), (std::vector<double>{1.0, 2.5, 0.0}));
  EXPECT_TRUE(cfg.real_list("time.frequencies").empty());

  EXPECT_EQ(parse_error(kMinimal + "[probe]\nposition = [1.0, -1.0]\n"),
            "in.cfg:4: key 'probe.position': element 2 must be >= 0, got -1");
  EXPECT_EQ(parse_error(kMinimal + "[probe]\nposition = [1.0, \"x\"]\n"),
            "in.cfg:4: key 'probe.position': element 2: expected a real number, got the string 'x'");
  EXPECT_EQ(parse_error(kMinimal + "[time]\nfrequencies = [0]\n"),
            "in.cfg:4: key 'time.frequencies': element 1 must be > 0, got 0");
  EXPECT_EQ(parse_error(kMinimal + "[probe]\nposition = [[1.0]]\n"),
            "in.cfg:4: key 'probe.position': element 1: expected a real number, got an array");
}

TEST(Config, UnknownKeyWithSuggestion) {
  // Edit distance.
  EXPECT_EQ(parse_error(kMinimal + "[domain]\nnxx = 64\n"),
            "in.cfg:4: key 'domain.nxx': unknown key (did you mean 'domain.nx'?)");
  EXPECT_EQ(parse_error(kMinimal + "[domian]\nnx = 64\n"),
            "in.cfg:3: key 'domian': unknown key: [domian] is not a known section (did you mean 'domain'?)");
  EXPECT_EQ(parse_error(kMinimal + "[fluid.viscosty]\n"),
            "in.cfg:3: key 'fluid.viscosty': unknown key: [fluid.viscosty] is not a known section");
  EXPECT_EQ(parse_error("[fluid]\nviscosty = 1\n"),
            "in.cfg:2: key 'fluid.viscosty': unknown key (did you mean 'fluid.viscosity'?)\n"
            "in.cfg: key 'fluid.viscosity': required but not given (set it in the file or with --set)");
  // The same leaf name in another section, and case.
  EXPECT_EQ(parse_error("nx = 64\n" + kMinimal),
            "in.cfg:1: key 'nx': unknown key (did you mean 'domain.nx'?)");
  EXPECT_EQ(parse_error("[fluid]\nviscosity = 1e-6\nnx = 64\n"),
            "in.cfg:3: key 'fluid.nx': unknown key (did you mean 'domain.nx'?)");
  EXPECT_EQ(parse_error(kMinimal + "[domain]\nNX = 64\n"),
            "in.cfg:4: key 'domain.NX': unknown key (did you mean 'domain.nx'?)");
  // Nothing close.
  EXPECT_EQ(parse_error(kMinimal + "[domain]\nzzzzzz = 1\n"), "in.cfg:4: key 'domain.zzzzzz': unknown key");
  // A misspelt key is never silently defaulted, also from --set.
  EXPECT_EQ(parse_error(kMinimal, {parse_set_argument("domain.nz=3", 5)}),
            "--set (argument 5): key 'domain.nz': unknown key (did you mean 'domain.nx' or 'domain.ny'?)");
  EXPECT_EQ(parse_error(kMinimal, {parse_set_argument("domain=3", 5)}),
            "--set (argument 5): key 'domain': is a section, not a key");
  // A quoted key containing a dot is not the dotted key.
  EXPECT_EQ(parse_error("\"domain.nx\" = 3\n" + kMinimal),
            "in.cfg:1: key '\"domain.nx\"': unknown key (did you mean 'domain.nx'?)");
}

TEST(Config, SectionsMustBeTables) {
  EXPECT_EQ(parse_error("domain = 3\n" + kMinimal),
            "in.cfg:1: key 'domain': expected a table (section [domain]), got the integer 3");
  EXPECT_EQ(parse_error(kMinimal + "[[domain]]\nnx = 3\n"),
            "in.cfg:3: key 'domain': must be a table [domain], not an array of tables [[domain]]");
  EXPECT_EQ(parse_error(kMinimal + "[[runs]]\nnx = 3\n"),
            "in.cfg:3: key 'runs': unknown key: [runs] is not a known section");
  EXPECT_EQ(parse_error(kMinimal + "[domain.nx]\n"),
            "in.cfg:3: key 'domain.nx': expected an integer, got a table");
}

TEST(Config, DuplicateKeys) {
  EXPECT_EQ(parse_error("[domain]\nnx = 1\nny = 2\nnx = 3\n" + kMinimal),
            "in.cfg:4: key 'domain.nx': duplicate key (first defined at line 2)");
  EXPECT_EQ(parse_error("[domain]\nnx = 1\n[domain]\nny = 2\n" + kMinimal),
            "in.cfg:3: key 'domain': duplicate table (first defined at line 1)");
  EXPECT_EQ(parse_error("domain.nx = 1\ndomain.nx = 2\n" + kMinimal),
            "in.cfg:2: key 'domain.nx': duplicate key (first defined at line 1)");
}

TEST(Config, BrokenSyntax) {
  std::string msg = parse_error("[domain]\nnx = = 3\n");
  EXPECT_EQ(msg.rfind("in.cfg:2: key 'domain.nx': invalid TOML syntax: ", 0), 0u) << msg;
  EXPECT_EQ(count_lines(msg), 1u);
  msg = parse_error(kMinimal + "[domain\nnx = 3\n");
  EXPECT_EQ(msg.rfind("in.cfg:3: invalid TOML syntax: ", 0), 0u) << msg;
  msg = parse_error(kMinimal + "[probe]\nposition = [1.0,\n");
  EXPECT_EQ(msg.rfind("in.cfg:", 0), 0u) << msg;
  EXPECT_NE(msg.find("invalid TOML syntax"), std::string::npos) << msg;
  msg = parse_error("nx 64\n");
  EXPECT_EQ(msg.rfind("in.cfg:1: invalid TOML syntax: ", 0), 0u) << msg;
  // --set problems are still reported alongside a syntax error.
  msg = parse_error("[domain\n", {parse_set_argument("domain.nz=1", 2)});
  EXPECT_EQ(count_lines(msg), 2u) << msg;
  EXPECT_NE(msg.find("\n--set (argument 2): key 'domain.nz': unknown key"), std::string::npos) << msg;
}

TEST(Config, EmptyFile) {
  for (const char* text : {"", "   \n\t\n", "# only a comment\n\n  # another\n", "\xEF\xBB\xBF\n"}) {
    EXPECT_EQ(parse_error(text), "in.cfg: input file is empty") << text;
  }
  EXPECT_EQ(parse_error("", {parse_set_argument("fluid.viscosity=1", 2)}), "in.cfg: input file is empty");
}

TEST(Config, BinaryFile) {
  EXPECT_EQ(parse_error(std::string_view("[domain]\nnx = 1\0\x01\n", 17)),
            "in.cfg:2: binary file (contains a NUL byte); expected a TOML text file");
  EXPECT_EQ(
      parse_error("[fluid]\nviscosity = 1e-6\n# caf\xC3\xA9 ok\ntitle = \"\xFF\xFE\"\n"),
      "in.cfg:4: binary file or not UTF-8 text (invalid UTF-8 byte sequence); expected a TOML text file");
  EXPECT_NE(parse_error("\xC0\xAF").find("in.cfg:1: binary file"), std::string::npos);  // overlong encoding
  EXPECT_NE(parse_error("\xED\xA0\x80").find("in.cfg:1: binary file"), std::string::npos);  // surrogate
  // Valid UTF-8 in strings is fine.
  EXPECT_EQ(parse(kMinimal + "[output]\nprefix = \"caf\xC3\xA9\"\n").string("output.prefix"), "caf\xC3\xA9");
}

TEST(Config, MissingRequiredKey) {
  EXPECT_EQ(parse_error("[domain]\nnx = 3\n"),
            "in.cfg: key 'fluid.viscosity': required but not given (set it in the file or with --set)");
  // A required key given with a bad value is reported once, for the bad value.
  EXPECT_EQ(parse_error("[fluid]\nviscosity = -1\n"), "in.cfg:2: key 'fluid.viscosity': must be > 0, got -1");
}

TEST(Config, CollectsAllDiagnosticsInOrder) {
  const std::string msg = parse_error(
      "[domain]\n"
      "nx = 0\n"
      "nz = 4\n"
      "[collision]\n"
      "model = \"lbgk\"\n"
      "[output]\n"
      "enabled = \"yes\"\n",
      {parse_set_argument("fluid.density=-1", 3), parse_set_argument("domian.nx=1", 5)});
  EXPECT_EQ(msg,
            "in.cfg:2: key 'domain.nx': must be in [1, 1e9], got 0\n"
            "in.cfg:3: key 'domain.nz': unknown key (did you mean 'domain.nx' or 'domain.ny'?)\n"
            "in.cfg:5: key 'collision.model': must be one of 'bgk', 'trt'; got 'lbgk' (did you mean 'bgk'?)\n"
            "in.cfg:7: key 'output.enabled': expected a boolean (true or false), got the string 'yes'\n"
            "in.cfg: key 'fluid.viscosity': required but not given (set it in the file or with --set)\n"
            "--set (argument 3): key 'fluid.density': must be > 0, got -1\n"
            "--set (argument 5): key 'domian.nx': unknown key (did you mean 'domain.nx'?)");
}

TEST(Config, RequiredHereButNotGiven) {
  const Config cfg = parse(kMinimal);
  EXPECT_EQ(input_error([&] { cfg.real("boundary.left.pressure"); }),
            "in.cfg: key 'boundary.left.pressure': required here but not given");
  EXPECT_EQ(cfg.where("boundary.left.pressure"), "in.cfg");
  EXPECT_FALSE(cfg.given("boundary.left.pressure"));
}

TEST(Config, ProgrammingErrors) {
  const Config cfg = parse(kMinimal);
  EXPECT_THROW(cfg.integer("domain.nz"), std::logic_error);
  EXPECT_THROW(cfg.real("domain.nx"), std::logic_error);
  EXPECT_THROW(cfg.string("output.enabled"), std::logic_error);
  EXPECT_THROW(cfg.real_list("fluid.viscosity"), std::logic_error);
  EXPECT_THROW(cfg.boolean("title"), std::logic_error);
  EXPECT_THROW(cfg.given("nope"), std::logic_error);
  EXPECT_THROW(cfg.where("nope"), std::logic_error);
  // std::logic_error is not an InputError (a bug, not bad input).
  try {
    cfg.integer("domain.nz");
  } catch (const InputError&) {
    ADD_FAILURE() << "InputError for a programming error";
  } catch (const std::logic_error&) {
  }
}

TEST(Config, Fail) {
  const Config cfg = parse("[domain]\nnx = 63\n" + kMinimal, {parse_set_argument("fluid.density=1", 4)});
  EXPECT_EQ(input_error([&] { cfg.fail("domain.nx", "must be even"); }),
            "in.cfg:2: key 'domain.nx': must be even");
  EXPECT_EQ(input_error([&] { cfg.fail("domain.ny", "must be even"); }),
            "in.cfg: key 'domain.ny': must be even (default value 32)");
  EXPECT_EQ(input_error([&] { cfg.fail("fluid.density", "too low"); }),
            "--set (argument 4): key 'fluid.density': too low");
  EXPECT_EQ(input_error([&] { cfg.fail("boundary.left.pressure", "needed"); }),
            "in.cfg: key 'boundary.left.pressure': needed");
  EXPECT_THROW(cfg.fail("nope", "x"), std::logic_error);
}

TEST(Config, CheckAllUsed) {
  const Config cfg = parse(kMinimal + "[boundary.left]\npressure = 5.0\n[domain]\nnx = 8\n",
                           {parse_set_argument("output.prefix=x", 2)});
  cfg.real("fluid.viscosity");
  cfg.string("boundary.left.type");  // "wall": the scene does not read the pressure
  cfg.explain_unused("boundary.left.pressure", "boundary.left.type is 'wall'");
  cfg.integer("domain.ny");  // defaults are never reported
  EXPECT_EQ(
      input_error([&] { cfg.check_all_used(); }),
      "in.cfg:4: key 'boundary.left.pressure': has no effect with this configuration (reason: "
      "boundary.left.type is 'wall')\n"
      "in.cfg:6: key 'domain.nx': has no effect with this configuration (reason: it is not read for the "
      "options chosen)\n"
      "--set (argument 2): key 'output.prefix': has no effect with this configuration (reason: it is not "
      "read for the options chosen)");
  cfg.integer("domain.nx");
  cfg.real("boundary.left.pressure");
  cfg.string("output.prefix");
  EXPECT_NO_THROW(cfg.check_all_used());
}

TEST(Config, ResolvedRoundTrip) {
  const Config cfg = parse(
      "[domain]\nnx = 128\n"
      "[fluid]\nviscosity = 0.1\ndensity = 1e300\n"
      "[boundary.left]\ntype = \"pressure\"\npressure = -0.0\n"
      "[time]\nfrequencies = [20e3, 1.0000000000000002, 3e-310]\n",
      {parse_set_argument("title=a \"quoted\" \\ title\ttab", 2)});
  const std::string text = cfg.resolved();
  EXPECT_NE(text.find("\n[domain]\nnx = 128  # cells, given\nny = 32  # cells, default\n"), std::string::npos)
      << text;
  EXPECT_NE(text.find("\n[boundary.left]\ntype = \"pressure\"  # given\npressure = -0.0  # Pa, given\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("title = \"a \\\"quoted\\\" \\\\ title\\ttab\"  # given\n"), std::string::npos) << text;
  EXPECT_NE(text.find("viscosity = 0.1  # m^2/s, given\n"), std::string::npos) << text;
  EXPECT_NE(text.find("density = 1e300  # kg/m^3, given\n"), std::string::npos) << text;
  EXPECT_NE(text.find("position = [0.5, 0.25]  # m, default\n"), std::string::npos) << text;
  EXPECT_NE(text.find("enabled = true  # -, default\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("title"), text.find("title = "));  // top-level key before any header
  EXPECT_LT(text.find("title = "), text.find("[domain]"));

  const Config again = Config::parse(text, "checkpoint", test_schema(), {});
  const Schema schema = test_schema();
  for (const KeySpec& k : schema.keys()) {
    ASSERT_EQ(cfg.given(k.name) || k.default_text.size() > 0, again.given(k.name)) << k.name;
    if (!again.given(k.name)) continue;
    switch (k.type) {
      case KeyType::kInteger:
        EXPECT_EQ(cfg.integer(k.name), again.integer(k.name)) << k.name;
        break;
      case KeyType::kReal:
        EXPECT_EQ(cfg.real(k.name), again.real(k.name)) << k.name;
        break;
      case KeyType::kBoolean:
        EXPECT_EQ(cfg.boolean(k.name), again.boolean(k.name)) << k.name;
        break;
      case KeyType::kString:
        EXPECT_EQ(cfg.string(k.name), again.string(k.name)) << k.name;
        break;
      case KeyType::kRealList:
        EXPECT_EQ(cfg.real_list(k.name), again.real_list(k.name)) << k.name;
        break;
    }
  }
  EXPECT_TRUE(std::signbit(again.real("boundary.left.pressure")));
  // Resolving again gives the same text, apart from the first line (the file name) and given|default.
  std::string second = again.resolved(), first = text;
  for (std::string* t : {&first, &second}) {
    t->erase(0, t->find('\n'));
    for (std::size_t p; (p = t->find("default\n")) != std::string::npos;) t->replace(p, 7, "given");
  }
  EXPECT_EQ(first, second);
}

TEST(Config, SchemaChecks) {
  Schema s;
  s.add({.name = "a.b", .type = KeyType::kInteger, .unit = "-", .doc = "x", .default_text = "1"});
  EXPECT_THROW(s.add({.name = "a.b", .type = KeyType::kInteger}), std::logic_error);    // duplicate
  EXPECT_THROW(s.add({.name = "a", .type = KeyType::kInteger}), std::logic_error);      // a section
  EXPECT_THROW(s.add({.name = "a.b.c", .type = KeyType::kInteger}), std::logic_error);  // under a key
  EXPECT_THROW(s.add({.name = "a..c", .type = KeyType::kInteger}), std::logic_error);
  EXPECT_THROW(s.add({.name = "a.c", .type = KeyType::kInteger, .default_text = "1.5"}), std::logic_error);
  EXPECT_THROW(s.add({.name = "a.c", .type = KeyType::kInteger, .default_text = "0", .min = 1}),
               std::logic_error);
  EXPECT_THROW(s.add({.name = "a.c", .type = KeyType::kReal, .default_text = "nan"}), std::logic_error);
  EXPECT_THROW(s.add({.name = "a.c", .type = KeyType::kString, .default_text = "\"x\"", .choices = {"y"}}),
               std::logic_error);
  EXPECT_THROW(s.add({.name = "a.c", .type = KeyType::kString, .default_text = "x"}),
               std::logic_error);  // unquoted
  EXPECT_THROW(s.add({.name = "a.c", .type = KeyType::kReal, .min = 2, .max = 1}), std::logic_error);
  EXPECT_THROW(s.add({.name = "a.c", .type = KeyType::kReal, .default_text = "1", .required = true}),
               std::logic_error);
  EXPECT_EQ(s.keys().size(), 1u);
  ASSERT_NE(s.find("a.b"), nullptr);
  EXPECT_EQ(s.find("a.b")->name, "a.b");
  EXPECT_EQ(s.find("a.x"), nullptr);
  EXPECT_TRUE(s.is_section("a"));
  EXPECT_FALSE(s.is_section("a.b"));

  const Schema t = test_schema();
  EXPECT_EQ(t.keys()[1].name, "domain.nx");  // insertion order
  const std::string md = t.markdown_table();
  EXPECT_EQ(md.rfind("| key | type | unit | default | range / choices | description |\n|---|", 0), 0u) << md;
  EXPECT_NE(md.find("| `domain.nx` | integer | cells | `64` | [1, 1e9] | Cells in x |\n"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| `fluid.viscosity` | real | m^2/s | required | > 0 | Kinematic viscosity |\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| `collision.model` | string |  | `\"trt\"` | `bgk`, `trt` | Collision operator |\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| `boundary.left.pressure` | real | Pa | (none) |  | Left pressure |\n"),
            std::string::npos)
      << md;
}

// The one escaper behind the resolved configuration (TOML), summary.json (JSON) and the XDMF indexes (XML):
// what each syntax reserves, and where JSON and TOML differ (\b \f, DEL, hex case).
TEST(Text, EscapesEachSyntaxAsItsStandardAsks) {
  const std::string s = "a\"b\\c\n\t\r\b\f\x01\x1f\x7f &<>' \xc3\xa9";
  EXPECT_EQ(quote(s, TextSyntax::kJson), "\"a\\\"b\\\\c\\n\\t\\r\\b\\f\\u0001\\u001f\x7f &<>' \xc3\xa9\"");
  EXPECT_EQ(quote(s, TextSyntax::kToml),
            "\"a\\\"b\\\\c\\n\\t\\r\\u0008\\u000C\\u0001\\u001F\\u007F &<>' \xc3\xa9\"");
  EXPECT_EQ(escape(s, TextSyntax::kXml), "a&quot;b\\c\n\t\r\b\f\x01\x1f\x7f &amp;&lt;&gt;&apos; \xc3\xa9");
  EXPECT_EQ(xml_unescape(escape(s, TextSyntax::kXml)), s);
  EXPECT_EQ(xml_unescape("&amp;lt; &unknown; & &quot"), "&lt; &unknown; & &quot");
  EXPECT_EQ(quote("", TextSyntax::kToml), "\"\"");
  EXPECT_EQ(escape(std::string(1, '\0'), TextSyntax::kJson), "\\u0000");
}

}  // namespace
}  // namespace bplbm::core
