// Helpers shared by the scene builders (private to bplbm_scenes).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "bplbm/core/config.hpp"
#include "bplbm/core/log.hpp"

namespace bplbm::scenes::detail {

inline bool from_command_line(const core::Config& cfg, const std::string& key) {
  return cfg.where(key).rfind("--set", 0) == 0;
}

/// Of two keys that say the same thing in two ways (fluid.tau / time.dt, run.steps / run.end_time), returns
/// the one that applies: exactly one must be given, except that a --set of one replaces the other from the
/// file.
inline std::string pick_alternative(const core::Config& cfg, const std::string& a, const std::string& b) {
  const bool ga = cfg.given(a), gb = cfg.given(b);
  if (!ga && !gb) cfg.fail(a, core::format("give one of '%s' and '%s'", a.c_str(), b.c_str()));
  if (ga && gb) {
    const bool ca = from_command_line(cfg, a), cb = from_command_line(cfg, b);
    if (ca == cb)
      cfg.fail(a, core::format("'%s' and '%s' are alternatives: give only one", a.c_str(), b.c_str()));
    const std::string& replaced = ca ? b : a;
    // Reading the replaced key marks it as used: the command line deliberately overrides it.
    if (replaced == "run.steps") {
      (void)cfg.integer(replaced);
    } else {
      (void)cfg.real(replaced);
    }
    return ca ? a : b;
  }
  return ga ? a : b;
}

/// The step at which the run ends: run.steps, or the first step with t >= run.end_time for a step of dt [s].
inline std::int64_t read_end_step(const core::Config& cfg, double dt) {
  if (pick_alternative(cfg, "run.steps", "run.end_time") == "run.steps") return cfg.integer("run.steps");
  return static_cast<std::int64_t>(std::ceil(cfg.real("run.end_time") / dt - 1e-9));
}

/// The [run] and [output] settings of the time loop (Settings: run::LoopSettings), for a step of dt [s].
template <class Settings>
void read_loop_settings(const core::Config& cfg, double dt, Settings& rs) {
  rs.end_step = read_end_step(cfg, dt);
  rs.check_interval = cfg.integer("run.check_interval");
  rs.progress_interval_s = cfg.real("run.progress_interval");
  rs.output_dir = cfg.string("output.dir");
  rs.output_interval = cfg.integer("output.interval");
  rs.write_final = cfg.boolean("output.final");
  rs.checkpoint_interval = cfg.integer("output.checkpoint_interval");
  rs.checkpoint_wall_interval_s = cfg.real("output.checkpoint_wall_interval");
  rs.checkpoint_keep = cfg.integer("output.checkpoint_keep");
  rs.wall_limit_s = cfg.real("run.wall_limit");
  rs.timer_sync = cfg.boolean("run.timer_sync");
}

/// The real list `key`, which must have exactly n entries (else the input error names the key).
inline std::vector<double> fixed_list(const core::Config& cfg, const char* key, std::size_t n) {
  const std::vector<double> v = cfg.real_list(key);
  if (v.size() != n) cfg.fail(key, core::format("must have %zu entries", n));
  return v;
}

/// Marks every key of the schema that starts with one of `prefixes` as not applying, with `reason`.
template <class Prefixes>
void explain_unused_sections(const core::Config& cfg, const core::Schema& schema, const Prefixes& prefixes,
                             const std::string& reason) {
  for (const core::KeySpec& k : schema.keys())
    for (const char* p : prefixes)
      if (k.name.rfind(p, 0) == 0) cfg.explain_unused(k.name, reason);
}

}  // namespace bplbm::scenes::detail
