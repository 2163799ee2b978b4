// kernel-bench: the bulk stream-collide kernel with a dense solid field against the pure-fluid kernel, on
// the same lattice, and the cost of each kind of run of eight cells (include/bplbm/lbm/solid_field.hpp).
//
// Usage:
//   mpirun -np N kernel-bench [--sample FILE] [--nx 2000] [--ny 2000] [--h 5e-4] [--ratio 0.85]
//                             [--tau 0.524] [--collision trt] [--smagorinsky C]
//                             [--weighting noble-torczynski] [--steps 8]
//                             [--repeats 11] [--precision double]
//
//   --sample FILE  grains from a prepared sample (the wellbore preparation's OUTPUT_DIR/sample.h5, group
//                  "dem": particle_x, particle_y, particle_radius in m), drawn with hydraulic radius
//                  RATIO x radius on cells of size H m. Without it: a jittered hexagonal packing of discs
//                  of radius 12-20 cells (the full wellbore's 6-10 mm at h = 0.5 mm), hydraulic radius
//                  RATIO x radius, on a pitch of 2 RATIO x 20 + 1 cells jittered by up to a cell.
//   --nx, --ny     lattice (periodic on every side; the grains move slowly, their fractions kept)
//   --tau          relaxation time (the TRT wellbore's was 0.524; with water it is 0.500024)
//   --collision    trt (magic parameter 1/4) or rr (docs/model.md §3.5)
//   --weighting    noble-torczynski (default) or linear (the water wellbore's)
//   --smagorinsky  rr only: the Smagorinsky constant C (docs/model.md §3.6); 0 (default) is no subgrid model
//   --steps        steps per timing; --repeats timings of each variant, interleaved; medians printed
//   --precision    double (default) or single: how the populations are stored (fluid.precision)
//
// Variants, each an exchange_halo() + stream_collide() per step:
//   pure fluid            no solid field (what bench-periodic.cfg runs)
//   field                 the grains' field as the coupled scenes use it
//   field, all fluid      the same field with every run marked fluid (the cost of the field's loop)
//   field, all edge       every run marked one grain's edge (grain 0, no interior lane)
//   field, all interior   every run marked one grain's deep interior (grain 0)
//   field, classes sorted the field's run classes sorted within each row: the same work without the
//                         changes of class along a row (mispredicted branches, momentum flushes)
// Times are rank 0's (the ranks wait for each other in the halo exchange every step).
#include <mpi.h>
#include <petscsys.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "bplbm/coupling/field_coverage.hpp"
#include "bplbm/io/array_group.hpp"
#include "bplbm/lbm/fluid.hpp"

namespace {

using namespace bplbm;

struct Options {
  std::string sample;
  std::int64_t nx = 2000, ny = 2000;
  double h = 5e-4, ratio = 0.85, tau = 0.524, smagorinsky = 0.0;
  std::string collision = "trt";
  coupling::Weighting weighting = coupling::Weighting::kNobleTorczynski;
  int steps = 8, repeats = 11;
  lbm::Precision precision = lbm::Precision::kDouble;
};

Options parse(int argc, char** argv) {
  Options o;
  auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc) throw std::invalid_argument(std::string(argv[i]) + " needs a value");
    return argv[++i];
  };
  auto number = [](const std::string& key, const std::string& s) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0' || !std::isfinite(v) || v <= 0.0)
      throw std::invalid_argument(key + " takes a positive number, not '" + s + "'");
    return v;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sample") {
      o.sample = value(i);
    } else if (a == "--nx") {
      o.nx = static_cast<std::int64_t>(number(a, value(i)));
    } else if (a == "--ny") {
      o.ny = static_cast<std::int64_t>(number(a, value(i)));
    } else if (a == "--h") {
      o.h = number(a, value(i));
    } else if (a == "--ratio") {
      o.ratio = number(a, value(i));
    } else if (a == "--tau") {
      o.tau = number(a, value(i));
      if (o.tau <= 0.5) throw std::invalid_argument("--tau must exceed 0.5");
    } else if (a == "--collision") {
      o.collision = value(i);
      if (o.collision != "trt" && o.collision != "rr")
        throw std::invalid_argument("--collision takes trt or rr, not '" + o.collision + "'");
    } else if (a == "--weighting") {
      o.weighting = coupling::weighting_from_name(value(i));
    } else if (a == "--smagorinsky") {
      o.smagorinsky = number(a, value(i));
    } else if (a == "--precision") {
      const std::string name = value(i);
      const auto p = core::find_by_name(lbm::kPrecisions, name);
      if (!p) throw std::invalid_argument("--precision takes double or single, not '" + name + "'");
      o.precision = *p;
    } else if (a == "--steps") {
      o.steps = static_cast<int>(number(a, value(i)));
    } else if (a == "--repeats") {
      o.repeats = static_cast<int>(number(a, value(i)));
    } else {
      throw std::invalid_argument("unknown argument '" + a + "' (see the head of drivers/kernel-bench.cpp)");
    }
  }
  if (o.nx < 16 || o.ny < 16) throw std::invalid_argument("--nx and --ny must be at least 16");
  if (o.smagorinsky > 0.0 && o.collision != "rr")
    throw std::invalid_argument("--smagorinsky needs --collision rr");
  return o;
}

// Lattice units: centre and hydraulic radius in cells.
std::vector<coupling::SolidDisc> grains(const Options& o) {
  std::vector<coupling::SolidDisc> discs;
  auto add = [&](double x, double y, double r) {
    // Slow rigid motion, so that every covered cell makes a solid velocity.
    discs.push_back({{x, y, r}, 1e-5, -1e-5, 1e-6});
  };
  if (!o.sample.empty()) {
    const io::ArrayGroup g = io::read_array_group(o.sample, "dem");
    const std::vector<double>&x = g.real("particle_x"), &y = g.real("particle_y"),
          &r = g.real("particle_radius");
    for (std::size_t i = 0; i < x.size(); ++i) add(x[i] / o.h, y[i] / o.h, o.ratio * r[i] / o.h);
    return discs;
  }
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> radius(12.0, 20.0), jitter(-1.0, 1.0);
  const double pitch = 2.0 * o.ratio * 20.0 + 1.0;
  for (int row = 0; (row + 0.5) * pitch * std::sqrt(0.75) < static_cast<double>(o.ny); ++row) {
    const double y = (row + 0.5) * pitch * std::sqrt(0.75);
    for (int col = 0; (col + 0.5) * pitch < static_cast<double>(o.nx); ++col) {
      const double x = (col + 0.5 + 0.5 * (row % 2)) * pitch;
      add(x + jitter(rng), y + jitter(rng), o.ratio * radius(rng));
    }
  }
  return discs;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int run(const Options& o) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  parallel::Decomposition dec(MPI_COMM_WORLD, o.nx, o.ny, true, true);
  lbm::SideSpecs sides;
  for (auto& s : sides) s.type = lbm::SideType::kPeriodic;
  lbm::FluidParams params;
  if (o.collision == "rr")
    params.collision = lbm::Rr::from_tau(o.tau, o.smagorinsky);
  else
    params.collision = lbm::Trt::from_tau(o.tau, 0.25);
  params.precision = o.precision;
  lbm::Fluid fluid(dec, params, sides);
  fluid.initialise([](std::int64_t, std::int64_t) { return lbm::Moments{1.0, 0.001, 0.0}; }, nullptr);

  const std::vector<coupling::SolidDisc> discs = grains(o);
  lbm::SolidField field;
  coupling::FieldCoverage coverage(discs.size(), dec.box(), fluid.grid(), o.weighting, o.tau, 0.05, true,
                                   field);
  std::vector<lbm::SolidCell> shared;
  coverage.update(discs, field, shared);

  // Shares of the run classes, over all ranks.
  double count[5] = {0, 0, 0, 0, 0};  // fluid, interior, edge, two grains, more
  for (const std::int32_t r : field.runs) {
    using F = lbm::SolidField;
    const int k = r == F::kFluidRun ? 0 : r == F::kTwoSolidRun ? 3 : r == F::kMixedRun ? 4 : r >= 0 ? 2 : 1;
    count[k] += 1.0;
  }
  MPI_Allreduce(MPI_IN_PLACE, count, 5, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  const double runs = count[0] + count[1] + count[2] + count[3] + count[4];

  auto marked = [&](std::int32_t every) {
    lbm::SolidField f = field;
    std::fill(f.runs.begin(), f.runs.end(), every);
    return f;
  };
  lbm::SolidField all_fluid = marked(lbm::SolidField::kFluidRun);
  lbm::SolidField all_edge = marked(lbm::SolidField::one_solid_run(0, 0));
  lbm::SolidField all_interior = marked(lbm::SolidField::interior_code(0));
  // The same classes, sorted within each row (each run then collided by a class not its own: the cost of
  // the same work without the changes of class along a row); a two-grain run keeps its grains.
  lbm::SolidField sorted = field;
  for (std::size_t j = 0; j < sorted.runs.size(); j += static_cast<std::size_t>(sorted.runs_per_row)) {
    std::vector<std::pair<std::int32_t, lbm::SolidField::TwoSolids>> row;
    for (std::size_t r = j; r < j + static_cast<std::size_t>(sorted.runs_per_row); ++r)
      row.emplace_back(sorted.runs[r], sorted.pairs[r]);
    std::stable_sort(row.begin(), row.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t r = 0; r < row.size(); ++r) {
      sorted.runs[j + r] = row[r].first;
      sorted.pairs[j + r] = row[r].second;
    }
  }

  struct Variant {
    const char* name;
    lbm::SolidField* field;
    bool shared_cells;
    std::vector<double> ms;
  };
  std::vector<Variant> variants = {{"pure fluid", nullptr, false, {}},
                                   {"field", &field, true, {}},
                                   {"field, all fluid", &all_fluid, false, {}},
                                   {"field, all edge", &all_edge, false, {}},
                                   {"field, all interior", &all_interior, false, {}},
                                   {"field, classes sorted", &sorted, false, {}}};
  auto time = [&](Variant& v) {
    fluid.set_solid_field(v.field);
    fluid.set_solid_cells(v.shared_cells ? shared : std::vector<lbm::SolidCell>{});
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = MPI_Wtime();
    for (int s = 0; s < o.steps; ++s) {
      fluid.exchange_halo();
      fluid.stream_collide();
    }
    v.ms.push_back((MPI_Wtime() - t0) / o.steps * 1e3);
    fluid.set_solid_field(nullptr);
    fluid.set_solid_cells({});
  };
  for (Variant& v : variants) time(v);  // warm-up: first touch, caches
  for (Variant& v : variants) v.ms.clear();
  for (int r = 0; r < o.repeats; ++r)
    for (Variant& v : variants) time(v);

  if (rank == 0) {
    std::printf(
        "kernel-bench: %lld x %lld cells on %d rank(s), %zu grains (%s), %s tau %.7g (Smagorinsky C %g), "
        "%s weighting, %s precision, %d steps x %d repeats\n",
        static_cast<long long>(o.nx), static_cast<long long>(o.ny), ranks, discs.size(),
        o.sample.empty() ? "hexagonal packing, radius 12-20 cells" : o.sample.c_str(), o.collision.c_str(),
        o.tau, o.smagorinsky, coupling::weighting_name(o.weighting),
        core::name_of(lbm::kPrecisions, o.precision), o.steps, o.repeats);
    std::printf(
        "runs of eight: fluid %.1f %%, deep interior %.1f %%, one grain's edge %.1f %%, two grains %.1f %%, "
        "more %.2f %%; cells shared by grains %zu (rank 0)\n",
        100.0 * count[0] / runs, 100.0 * count[1] / runs, 100.0 * count[2] / runs, 100.0 * count[3] / runs,
        100.0 * count[4] / runs, shared.size());
    const double pure = median(variants[0].ms);
    std::printf("%-22s %10s %10s %14s\n", "variant", "ms/step", "/ pure", "MLUPS (all)");
    for (const Variant& v : variants) {
      const double ms = median(v.ms);
      std::printf("%-22s %10.3f %10.3f %14.1f\n", v.name, ms, ms / pure,
                  static_cast<double>(o.nx * o.ny) / (ms * 1e3));
    }
    std::printf("ratio pure / field: %.3f\n", pure / median(variants[1].ms));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  PetscInitialize(&argc, &argv, nullptr, nullptr);
  int code = 0;
  try {
    code = run(parse(argc, argv));
  } catch (const std::exception& e) {
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    if (rank == 0) std::fprintf(stderr, "kernel-bench: %s\n", e.what());
    code = 2;
  }
  PetscFinalize();
  return code;
}
