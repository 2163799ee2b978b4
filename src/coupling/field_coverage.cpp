#include "bplbm/coupling/field_coverage.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace bplbm::coupling {

FieldCoverage::FieldCoverage(std::size_t solids, const parallel::Box& box, const lbm::LocalGrid& grid,
                             Weighting weighting, double tau, double tolerance, bool interior,
                             lbm::SolidField& field)
    : box_(box),
      grid_(grid),
      weighting_(weighting),
      tau_(tau),
      tolerance_(tolerance),
      interior_(interior),
      cache_(solids) {
  if (!(tolerance >= 0.0)) throw std::invalid_argument("FieldCoverage: the tolerance must be >= 0");
  if (solids >= static_cast<std::size_t>(lbm::SolidField::kMaxSolids))
    throw std::invalid_argument("FieldCoverage: at most 8388607 solids");
  const std::size_t n = static_cast<std::size_t>(grid.plane);
  count_.assign(n, 0);
  key_.assign(n, 0);
  last_id_.assign(n, -1);
  last_.assign(n, Entry{0, 0.0, false});
  dirty_flag_.assign(n, 0);
  field.code.assign(n, lbm::SolidField::kNone);
  field.weight.assign(n, 0.0);
  field.xs = box.xs;
  field.ys = box.ys;
  for (std::vector<double>* v : {&field.x, &field.y, &field.ux, &field.uy, &field.omega})
    v->assign(solids, 0.0);
  field.momentum.assign(3 * solids, 0.0);
  field.runs_per_row = box.xm / 8;
  field.runs.assign(static_cast<std::size_t>(field.runs_per_row * box.ym), lbm::SolidField::kFluidRun);
  field.pairs.assign(field.runs.size(), lbm::SolidField::TwoSolids{});
  run_dirty_.assign(field.runs.size(), 0);
}

void FieldCoverage::compute(const Disc& disc, std::vector<Entry>& out) const {
  out.clear();
  const CellRange range = covered_cells_in(disc, box_);
  for (std::int64_t gj = range.j0; gj < range.j1; ++gj) {
    for (std::int64_t gi = range.i0; gi < range.i1; ++gi) {
      const std::ptrdiff_t offset = grid_.index(gi - box_.xs, gj - box_.ys);
      if (cell_deep_inside(gi, gj, disc)) {
        out.push_back({offset, 1.0, true});
        continue;
      }
      const double eps = cell_solid_fraction(gi, gj, disc);
      if (eps > 0.0) out.push_back({offset, eps, false});
    }
  }
}

FieldCoverage::Entry FieldCoverage::entry_of(std::int32_t id, std::ptrdiff_t offset) const {
  const Cached& c = cache_[static_cast<std::size_t>(id)];
  const Disc disc{c.x, c.y, c.r};
  const std::int64_t gi = box_.xs + grid_.column(offset), gj = box_.ys + grid_.row(offset);
  if (cell_deep_inside(gi, gj, disc)) return {offset, 1.0, true};
  return {offset, cell_solid_fraction(gi, gj, disc), false};
}

void FieldCoverage::touch(std::ptrdiff_t offset) {
  char& flag = dirty_flag_[static_cast<std::size_t>(offset)];
  if (!flag) {
    flag = 1;
    dirty_.push_back(offset);
  }
}

void FieldCoverage::add(std::ptrdiff_t offset, std::int32_t id, double epsilon, bool deep) {
  const std::size_t o = static_cast<std::size_t>(offset);
  if (count_[o] == 1) {
    members_[offset] = {key_[o] - 1, id};
  } else if (count_[o] >= 2) {
    members_[offset].push_back(id);
  }
  if (count_[o] == 0xffff) throw std::runtime_error("FieldCoverage: more than 65535 discs cover one cell");
  ++count_[o];
  key_[o] ^= id + 1;
  last_id_[o] = id;
  last_[o] = {offset, epsilon, deep};
  touch(offset);
}

void FieldCoverage::remove(std::ptrdiff_t offset, std::int32_t id) {
  const std::size_t o = static_cast<std::size_t>(offset);
  if (count_[o] >= 2) {
    auto it = members_.find(offset);
    std::vector<std::int32_t>& m = it->second;
    m.erase(std::find(m.begin(), m.end(), id));
    if (count_[o] == 2) members_.erase(it);
  }
  --count_[o];
  key_[o] ^= id + 1;
  touch(offset);
}

void FieldCoverage::resolve(lbm::SolidField& field) {
  // The changed cells' codes and weights.
  for (std::ptrdiff_t offset : dirty_) {
    const std::size_t o = static_cast<std::size_t>(offset);
    dirty_flag_[o] = 0;
    const std::int64_t i = grid_.column(offset), j = grid_.row(offset);
    if (i / 8 < field.runs_per_row) {  // its run of eight is classed anew below
      const std::size_t r = static_cast<std::size_t>(j * field.runs_per_row + i / 8);
      if (!run_dirty_[r]) {
        run_dirty_[r] = 1;
        dirty_runs_.push_back(r);
      }
    }
    if (count_[o] == 0) {
      field.code[o] = lbm::SolidField::kNone;
      field.weight[o] = 0.0;
    } else if (count_[o] == 1) {
      const std::int32_t id = key_[o] - 1;
      const Entry e = last_id_[o] == id ? last_[o] : entry_of(id, offset);
      if (interior_ && e.deep) {
        field.code[o] = lbm::SolidField::interior_code(id);
        field.weight[o] = 1.0;
      } else {
        field.code[o] = id;
        field.weight[o] = weight(weighting_, e.epsilon, tau_);
      }
    } else {
      field.code[o] = lbm::SolidField::kListed;
      field.weight[o] = 0.0;
    }
  }
  // The classes of the runs of eight that hold a changed cell.
  for (std::size_t r : dirty_runs_) {
    run_dirty_[r] = 0;
    const std::int64_t j = static_cast<std::int64_t>(r) / field.runs_per_row;
    const std::int64_t i0 = (static_cast<std::int64_t>(r) % field.runs_per_row) * 8;
    const std::size_t c = static_cast<std::size_t>(grid_.index(i0, j));
    const std::int32_t first = field.code[c];
    bool fluid = true, interior = first <= -3, more = false;
    lbm::SolidField::TwoSolids two;
    unsigned inner = 0;
    for (std::size_t l = 0; l < 8; ++l) {
      const std::int32_t code = field.code[c + l];
      fluid = fluid && (code == lbm::SolidField::kNone || code == lbm::SolidField::kListed);
      interior = interior && code == first;
      if (code >= 0 || code <= -3) {
        const std::int32_t id = code >= 0 ? code : lbm::SolidField::interior_id(code);
        const auto bit = static_cast<std::uint8_t>(1u << l);
        if (two.first < 0 || id == two.first) {
          two.first = id;
          two.first_lanes |= bit;
        } else if (two.second < 0 || id == two.second) {
          two.second = id;
          two.second_lanes |= bit;
        } else {
          more = true;
        }
        inner |= static_cast<unsigned>(code <= -3) << l;
      }
    }
    two.inner = static_cast<std::uint8_t>(inner);
    if (fluid) {
      field.runs[r] = lbm::SolidField::kFluidRun;
    } else if (interior) {
      field.runs[r] = first;
    } else if (two.second < 0) {
      field.runs[r] = lbm::SolidField::one_solid_run(two.first, inner);
    } else if (!more) {
      field.runs[r] = lbm::SolidField::kTwoSolidRun;
      field.pairs[r] = two;
    } else {
      field.runs[r] = lbm::SolidField::kMixedRun;
    }
  }
  dirty_runs_.clear();
  dirty_.clear();
}

void FieldCoverage::resize(std::size_t solids, lbm::SolidField& field) {
  if (solids < cache_.size()) throw std::invalid_argument("FieldCoverage::resize: slots cannot shrink");
  if (solids >= static_cast<std::size_t>(lbm::SolidField::kMaxSolids))
    throw std::invalid_argument("FieldCoverage: at most 8388607 solids");
  cache_.resize(solids);
  for (std::vector<double>* v : {&field.x, &field.y, &field.ux, &field.uy, &field.omega})
    v->resize(solids, 0.0);
  field.momentum.resize(3 * solids, 0.0);
}

void FieldCoverage::vacate(std::size_t d) {
  Cached& c = cache_[d];
  for (const Entry& e : c.cells) remove(e.offset, static_cast<std::int32_t>(d));
  c.cells.clear();
  c.r = -1.0;
}

void FieldCoverage::place(std::size_t d, double x, double y, double r) {
  vacate(d);
  Cached& c = cache_[d];
  c.x = x;
  c.y = y;
  c.r = r;
  if (r < 0.0) return;
  compute(Disc{x, y, r}, c.cells);
  for (const Entry& e : c.cells) add(e.offset, static_cast<std::int32_t>(d), e.epsilon, e.deep);
}

std::vector<double> FieldCoverage::cached_positions() const {
  std::vector<double> xyr;
  xyr.reserve(3 * cache_.size());
  for (const Cached& c : cache_) {
    xyr.push_back(c.x);
    xyr.push_back(c.y);
    xyr.push_back(c.r);
  }
  return xyr;
}

void FieldCoverage::restore_cache(const std::vector<double>& xyr, lbm::SolidField& field) {
  if (xyr.size() != 3 * cache_.size())
    throw std::invalid_argument("FieldCoverage::restore_cache: one position per disc");
  for (std::size_t d = 0; d < cache_.size(); ++d) {
    const std::int32_t id = static_cast<std::int32_t>(d);
    Cached& c = cache_[d];
    for (const Entry& e : c.cells) remove(e.offset, id);
    c.cells.clear();
    c.x = xyr[3 * d];
    c.y = xyr[3 * d + 1];
    c.r = xyr[3 * d + 2];
    if (c.r < 0.0) continue;
    compute(Disc{c.x, c.y, c.r}, c.cells);
    for (const Entry& e : c.cells) add(e.offset, id, e.epsilon, e.deep);
  }
  resolve(field);
}

void FieldCoverage::update(const std::vector<SolidDisc>& discs, lbm::SolidField& field,
                           std::vector<lbm::SolidCell>& shared, std::int64_t* dropped) {
  if (discs.size() != cache_.size()) throw std::invalid_argument("FieldCoverage::update: disc count changed");
  for (std::size_t d = 0; d < discs.size(); ++d) {
    const std::int32_t id = static_cast<std::int32_t>(d);
    const Disc& disc = discs[d].disc;
    Cached& c = cache_[d];
    field.x[d] = disc.x;
    field.y[d] = disc.y;
    field.ux[d] = discs[d].ux;
    field.uy[d] = discs[d].uy;
    field.omega[d] = discs[d].omega;
    if (disc.r < 0.0) {  // an empty slot
      if (c.r >= 0.0 || !c.cells.empty()) vacate(d);
      continue;
    }
    if (c.r == disc.r && std::abs(disc.x - c.x) <= tolerance_ && std::abs(disc.y - c.y) <= tolerance_) {
      ++reused_;
      continue;
    }
    ++recomputed_;
    compute(disc, scratch_);
    // Merge the old and the new cells (both in plane order): only cells whose share changed are touched.
    std::size_t a = 0, b = 0;
    const std::vector<Entry>& old = c.cells;
    while (a < old.size() || b < scratch_.size()) {
      if (b == scratch_.size() || (a < old.size() && old[a].offset < scratch_[b].offset)) {
        remove(old[a++].offset, id);
      } else if (a == old.size() || scratch_[b].offset < old[a].offset) {
        const Entry& e = scratch_[b++];
        add(e.offset, id, e.epsilon, e.deep);
      } else {
        const Entry& e = scratch_[b++];
        const Entry& f = old[a++];
        if (e.epsilon != f.epsilon || e.deep != f.deep) {
          const std::size_t o = static_cast<std::size_t>(e.offset);
          last_id_[o] = id;
          last_[o] = e;
          touch(e.offset);
        }
      }
    }
    c.cells.swap(scratch_);
    c.x = disc.x;
    c.y = disc.y;
    c.r = disc.r;
  }
  resolve(field);
  std::fill(field.momentum.begin(), field.momentum.end(), 0.0);
  // The cells of several discs, with the velocities of now.
  std::int64_t lost = 0;
  shared.clear();
  for (const auto& [offset, ids] : members_) {
    shares_.clear();
    for (std::int32_t id : ids) shares_.push_back({entry_of(id, offset).epsilon, id});
    shared.push_back(make_solid_cell(offset, shares_.data(), static_cast<int>(shares_.size()), discs, box_,
                                     grid_, weighting_, tau_, lost));
  }
  if (dropped != nullptr) *dropped = lost;
}

}  // namespace bplbm::coupling
