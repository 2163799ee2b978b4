// run::time_step(): the order of a step's stages is the function's, whatever order a scene sets its pieces
// in, and only the pieces given become stages.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "bplbm/run/time_step.hpp"

namespace {

using bplbm::run::Stage;
using bplbm::run::StepPieces;

std::vector<std::string> names(const std::vector<Stage>& stages) {
  std::vector<std::string> n;
  for (const Stage& s : stages) n.push_back(s.name);
  return n;
}

TEST(TimeStep, SceneStagesTakeTheirPlaceAroundTheStep) {
  std::vector<std::string> ran;
  auto note = [&](const char* name) { return [&ran, name](std::int64_t, double) { ran.push_back(name); }; };
  StepPieces p;
  p.track = {"analysis_track", Stage::Kind::kOther, note("analysis_track")};
  p.outlet = note("particle_outlet");
  p.boundary_ramp = note("boundary_ramp");
  p.pressure_schedule = note("pressure_schedule");
  p.obstacles = {"coupling", Stage::Kind::kCompute, note("coupling")};
  const std::vector<Stage> step = bplbm::run::time_step(p);
  const std::vector<std::string> expected = {"coupling", "pressure_schedule", "boundary_ramp",
                                             "particle_outlet", "analysis_track"};
  EXPECT_EQ(names(step), expected);
  for (const Stage& s : step) s.run(1, 0.0);
  EXPECT_EQ(ran, expected);
  EXPECT_EQ(step[0].kind, Stage::Kind::kCompute);
  EXPECT_EQ(step[1].kind, Stage::Kind::kOther);
}

TEST(TimeStep, NoPiecesNoStages) { EXPECT_TRUE(bplbm::run::time_step(StepPieces{}).empty()); }

}  // namespace
