// The name tables of the models chosen by name: the schema's choices, the parsers and the printed names all
// come from one table per family, so they agree; unknown names are rejected with the known ones listed.
#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "bplbm/core/name_table.hpp"
#include "bplbm/coupling/coverage.hpp"
#include "bplbm/dem/bond_model.hpp"
#include "bplbm/dem/contact_model.hpp"
#include "bplbm/lbm/boundary.hpp"
#include "bplbm/lbm/collision.hpp"
#include "bplbm/lbm/fluid.hpp"
#include "bplbm/scenes/schema.hpp"

namespace bplbm {
namespace {

const core::KeySpec& key(const std::string& name) {
  for (const core::KeySpec& k : scenes::input_schema().keys())
    if (k.name == name) return k;
  throw std::logic_error("no key " + name);
}

/// Every row's name parses to its value and prints back as itself.
template <class Table, class Parse, class Print>
void expect_round_trip(const Table& table, Parse parse, Print print) {
  for (const auto& row : table) {
    EXPECT_EQ(parse(row.name), row.value) << row.name;
    EXPECT_STREQ(print(row.value), row.name);
    EXPECT_GT(std::string(row.help).size(), 0u) << row.name;
  }
}

TEST(NameTable, LooksUpBothWaysAndListsTheKnownNames) {
  enum class Fruit { kApple, kPear };
  static constexpr core::NameTable<Fruit, 2> fruits{
      {{"apple", Fruit::kApple, "red"}, {"pear", Fruit::kPear, "green"}}};
  static_assert(core::find_by_name(fruits, "pear") == Fruit::kPear);
  static_assert(!core::find_by_name(fruits, "plum"));
  static_assert(std::string_view(core::name_of(fruits, Fruit::kApple)) == "apple");
  EXPECT_EQ(core::names_of(fruits), (std::vector<std::string>{"apple", "pear"}));
  EXPECT_EQ(core::describe(fruits, " or "), "apple (red) or pear (green)");
  try {
    (void)core::value_of(fruits, "plum", "fruit");
    FAIL() << "plum was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown fruit 'plum' (known: apple, pear)");
  }
}

TEST(NameTable, SchemaChoicesAreTheTables) {
  EXPECT_EQ(key("fluid.collision").choices, core::names_of(lbm::kCollisionOperators));
  EXPECT_EQ(key("boundary.left.type").choices, core::names_of(lbm::kSideTypes));
  EXPECT_EQ(key("boundary.top.pressure_scheme").choices, core::names_of(lbm::kPressureSchemes));
  EXPECT_EQ(key("coupling.weighting").choices, core::names_of(coupling::kWeightings));
  EXPECT_EQ(key("coupling.interior").choices, core::names_of(coupling::kInteriorRules));
  EXPECT_EQ(key("contact.model").choices, core::names_of(dem::kContactLaws));
  std::vector<std::string> bonds = core::names_of(dem::kBondLaws);
  bonds.insert(bonds.begin(), "none");
  EXPECT_EQ(key("bond.model").choices, bonds);
  // The order the schema's "must be one of" error and inputs/README.md show.
  EXPECT_EQ(key("fluid.collision").choices, (std::vector<std::string>{"bgk", "trt", "mrt", "rr"}));
  EXPECT_EQ(key("boundary.left.type").choices,
            (std::vector<std::string>{"periodic", "wall", "pressure", "velocity", "parabolic", "outflow"}));
  EXPECT_EQ(key("coupling.weighting").choices, (std::vector<std::string>{"linear", "noble-torczynski"}));
  // Each default is one of the names.
  for (const char* k : {"fluid.collision", "boundary.left.pressure_scheme", "coupling.weighting",
                        "coupling.interior", "bond.model"}) {
    const core::KeySpec& spec = key(k);
    const std::string def = spec.default_text.substr(1, spec.default_text.size() - 2);  // unquoted
    EXPECT_NE(std::find(spec.choices.begin(), spec.choices.end(), def), spec.choices.end()) << k;
  }
}

TEST(NameTable, ParsersAndPrintedNamesAgree) {
  expect_round_trip(coupling::kWeightings, coupling::weighting_from_name, coupling::weighting_name);
  expect_round_trip(coupling::kInteriorRules, coupling::interior_rule_from_name,
                    coupling::interior_rule_name);
  expect_round_trip(dem::kContactLaws, dem::contact_law_from_name, dem::contact_law_name);
  expect_round_trip(dem::kBondLaws, dem::bond_law_from_name, dem::bond_law_name);
  expect_round_trip(
      lbm::kSideTypes, [](const char* n) { return core::value_of(lbm::kSideTypes, n, "boundary type"); },
      lbm::side_type_name);
  EXPECT_STREQ(lbm::collision_name(lbm::Bgk{1.0}), "bgk");
  EXPECT_STREQ(lbm::collision_name(lbm::Trt::from_tau(0.8, 0.1875)), "trt");
  EXPECT_STREQ(lbm::collision_name(lbm::Mrt{1.64, 1.54, 1.2, 1.25}), "mrt");
  EXPECT_STREQ(lbm::collision_name(lbm::Rr::from_tau(0.5001, 0.1)), "rr");
  EXPECT_THROW(coupling::weighting_from_name("quadratic"), std::invalid_argument);
  EXPECT_THROW(coupling::interior_rule_from_name("ibm"), std::invalid_argument);
  try {
    (void)dem::contact_law_from_name("hertz");
    FAIL() << "hertz was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown contact law 'hertz' (known: linear-spring-dashpot)");
  }
}

TEST(NameTable, CellTypesKeepTheirIntegersAndLegend) {
  EXPECT_EQ(static_cast<int>(lbm::CellType::kFluid), 0);
  EXPECT_EQ(static_cast<int>(lbm::CellType::kNextToWall), 1);
  EXPECT_EQ(static_cast<int>(lbm::CellType::kPressureNode), 2);
  EXPECT_EQ(static_cast<int>(lbm::CellType::kVelocityNode), 3);
  EXPECT_EQ(static_cast<int>(lbm::CellType::kOutflow), 4);
  EXPECT_EQ(lbm::cell_type_legend(),
            "0 fluid, 1 next to a wall, 2 pressure node, 3 velocity node, 4 outflow");
}

}  // namespace
}  // namespace bplbm
