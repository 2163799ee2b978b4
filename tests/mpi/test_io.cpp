// MPI tests of the io module: field files on several decompositions, N -> M rank reads, checkpoints and the
// XDMF index of parallel field files. Run with mpirun at 1, 2, 3 or more ranks; only rank 0 prints
// GoogleTest output (other ranks print their failures, tagged with the rank). The serial parts of the
// module (summary.json, series.csv, XDMF text, serial HDF5 files) are tested in
// tests/unit/test_io_serial.cpp.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <mpi.h>
#include <stdlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "../text_files.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/io/checkpoint.hpp"
#include "bplbm/io/field_file.hpp"
#include "bplbm/io/hdf5.hpp"
#include "bplbm/io/xdmf.hpp"

namespace {

using bplbm::core::IoError;
using namespace bplbm::io;

std::string g_dir;  // scratch directory shared by all ranks

constexpr std::int64_t kNx = 37, kNy = 23;

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int world_size() {
  int s = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}
std::string scratch(const std::string& name) { return g_dir + "/" + name; }

// ---- decompositions -------------------------------------------------------------------------------------

std::vector<std::int64_t> split(std::int64_t n, int parts, bool skewed) {
  std::vector<std::int64_t> b(parts + 1);
  for (int k = 0; k <= parts; ++k) b[k] = skewed ? n * k * k / (std::int64_t{parts} * parts) : n * k / parts;
  return b;
}

Box grid_box(int rank, int px, int py, bool skewed) {
  const auto bx = split(kNx, px, skewed), by = split(kNy, py, skewed);
  const int rx = rank % px, ry = rank / px;
  return {kNx, kNy, bx[rx], by[ry], bx[rx + 1] - bx[rx], by[ry + 1] - by[ry]};
}

enum class Layout { kGrid, kColumnsSkewed, kRowsSkewed, kStripThenColumns, kEmptyFirst, kWhole };
const Layout kLayouts[] = {Layout::kGrid, Layout::kColumnsSkewed, Layout::kRowsSkewed,
                           Layout::kStripThenColumns, Layout::kEmptyFirst};

/// The box of `rank` among `size` ranks; every layout depends on the rank count.
Box make_box(Layout layout, int rank, int size) {
  switch (layout) {
    case Layout::kGrid: {  // py = largest divisor <= sqrt(size): 2 -> 2x1, 3 -> 3x1, 4 -> 2x2, 6 -> 3x2
      int py = 1;
      for (int d = 1; d * d <= size; ++d)
        if (size % d == 0) py = d;
      return grid_box(rank, size / py, py, false);
    }
    case Layout::kColumnsSkewed:
      return grid_box(rank, size, 1, true);
    case Layout::kRowsSkewed:
      return grid_box(rank, 1, size, true);
    case Layout::kStripThenColumns: {  // rank 0: bottom third, full width; the others split the rest along x
      if (size == 1) return {kNx, kNy, 0, 0, kNx, kNy};
      const std::int64_t y0 = kNy / 3;
      if (rank == 0) return {kNx, kNy, 0, 0, kNx, y0};
      const auto bx = split(kNx, size - 1, false);
      return {kNx, kNy, bx[rank - 1], y0, bx[rank] - bx[rank - 1], kNy - y0};
    }
    case Layout::kEmptyFirst: {  // rank 0 owns nothing (if there are other ranks)
      if (size == 1) return {kNx, kNy, 0, 0, kNx, kNy};
      if (rank == 0) return {kNx, kNy, 0, 0, 0, kNy};
      const auto bx = split(kNx, size - 1, true);
      return {kNx, kNy, bx[rank - 1], 0, bx[rank] - bx[rank - 1], kNy};
    }
    case Layout::kWhole:
      return {kNx, kNy, 0, 0, kNx, kNy};
  }
  return {};
}

Box world_box(Layout layout) { return make_box(layout, world_rank(), world_size()); }

/// Communicator of rank 0 alone (MPI_COMM_NULL elsewhere); freed by the destructor.
struct SoloComm {
  MPI_Comm comm = MPI_COMM_NULL;
  SoloComm() { MPI_Comm_split(MPI_COMM_WORLD, world_rank() == 0 ? 0 : MPI_UNDEFINED, 0, &comm); }
  ~SoloComm() {
    if (comm != MPI_COMM_NULL) MPI_Comm_free(&comm);
  }
};

// ---- test values ----------------------------------------------------------------------------------------

std::uint64_t mix(std::uint64_t x) {  // splitmix64 finaliser
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// Arbitrary bit patterns (any finite double, denormals included) plus a few special values.
double value(std::int64_t i, std::int64_t j, int seed) {
  if (j == 0 && i < 4) {
    const double special[] = {-0.0, std::numeric_limits<double>::denorm_min(),
                              std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::max()};
    return special[i];
  }
  std::uint64_t bits = mix((static_cast<std::uint64_t>(i) << 32) ^ static_cast<std::uint64_t>(j) ^
                           (static_cast<std::uint64_t>(seed) << 48));
  if (((bits >> 52) & 0x7ff) == 0x7ff) bits &= ~(std::uint64_t{1} << 62);  // no NaN / Inf
  return std::bit_cast<double>(bits);
}

std::int32_t ivalue(std::int64_t i, std::int64_t j) {
  return static_cast<std::int32_t>(mix(static_cast<std::uint64_t>(j * 1000 + i)));
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

const std::uint64_t kSentinelBits = 0x7ff8dead0000beefULL;  // a NaN payload: halo cells must keep it

/// The owned box inside a padded array with a halo and an odd row stride.
struct Padded {
  Box box;
  std::int64_t halo = 2;
  std::ptrdiff_t stride;
  std::vector<double> a;

  explicit Padded(const Box& b)
      : box(b),
        stride(b.xm + 2 * halo + 3),
        a(static_cast<std::size_t>((b.ym + 2 * halo) * stride), std::bit_cast<double>(kSentinelBits)) {}
  double* origin() { return a.data() + halo * stride + halo; }
  const double* origin() const { return a.data() + halo * stride + halo; }
  LocalField view() const { return {origin(), stride}; }
  LocalFieldMut mut() { return {origin(), stride}; }
  void fill(int seed) {
    for (std::int64_t j = 0; j < box.ym; ++j)
      for (std::int64_t i = 0; i < box.xm; ++i)
        origin()[j * stride + i] = value(box.xs + i, box.ys + j, seed);
  }
  /// Owned cells that differ from value(., ., seed) plus padding cells that lost the sentinel.
  std::int64_t mismatches(int seed) const {
    std::int64_t bad = 0;
    for (std::int64_t r = 0; r < box.ym + 2 * halo; ++r)
      for (std::int64_t c = 0; c < stride; ++c) {
        const double v = a[r * stride + c];
        const std::int64_t i = c - halo, j = r - halo;
        const bool owned = i >= 0 && i < box.xm && j >= 0 && j < box.ym;
        if (owned ? !same_bits(v, value(box.xs + i, box.ys + j, seed))
                  : std::bit_cast<std::uint64_t>(v) != kSentinelBits)
          ++bad;
      }
    return bad;
  }
};

/// Sum over the ranks of comm (so every rank asserts the same number).
std::int64_t total(MPI_Comm comm, std::int64_t v) {
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT64_T, MPI_SUM, comm);
  return v;
}

void write_field(MPI_Comm comm, const std::string& path, const Box& box, int seed) {
  Padded p(box);
  p.fill(seed);
  FieldFile file = FieldFile::create(comm, path, box);
  file.write_scalar("rho", p.view());
  file.close();
}

/// Reads "rho" on `comm` with `box` and returns the number of wrong cells over all ranks of comm.
std::int64_t read_mismatches(MPI_Comm comm, const std::string& path, const Box& box, int seed) {
  Padded p(box);
  const FieldFile file = FieldFile::open(comm, path, box);
  file.read_scalar("rho", p.mut());
  return total(comm, p.mismatches(seed));
}

// ---- serial HDF5 inspection (rank 0) ----------------------------------------------------------------------

/// Shape of dataset `name` in `path`, empty if the file or the dataset is missing.
std::vector<hsize_t> dataset_shape(const std::string& path, const std::string& name) {
  bplbm::io::hdf5::silence_errors();
  std::vector<hsize_t> shape;
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) return shape;
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) > 0) {
    const hid_t dset = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
    const hid_t space = H5Dget_space(dset);
    shape.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
    H5Sget_simple_extent_dims(space, shape.data(), nullptr);
    H5Sclose(space);
    H5Dclose(dset);
  }
  H5Fclose(file);
  return shape;
}

template <class T>
std::vector<T> read_whole(const std::string& path, const std::string& name, hid_t mem_type,
                          H5T_class_t* class_out) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t dset = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  const hid_t space = H5Dget_space(dset);
  const hid_t type = H5Dget_type(dset);
  *class_out = H5Tget_class(type);
  std::vector<T> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  H5Dread(dset, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  H5Tclose(type);
  H5Sclose(space);
  H5Dclose(dset);
  H5Fclose(file);
  return out;
}

using bplbm::testing::slurp;
using bplbm::testing::spit;

// ---- FieldFile --------------------------------------------------------------------------------------------

TEST(FieldFile, RoundTripOnEveryLayout) {
  int seed = 10;
  for (const Layout layout : kLayouts) {
    const std::string path = scratch("same_" + std::to_string(seed) + ".h5");
    write_field(MPI_COMM_WORLD, path, world_box(layout), seed);
    EXPECT_EQ(read_mismatches(MPI_COMM_WORLD, path, world_box(layout), seed), 0) << "layout " << seed - 10;
    ++seed;
  }
}

TEST(FieldFile, GlobalLayoutIsRowMajorYX) {
  const std::string path = scratch("layout.h5");
  write_field(MPI_COMM_WORLD, path, world_box(Layout::kStripThenColumns), 3);
  if (world_rank() == 0) {
    ASSERT_EQ(dataset_shape(path, "rho"), (std::vector<hsize_t>{kNy, kNx}));
    H5T_class_t cls;
    const auto all = read_whole<double>(path, "rho", H5T_NATIVE_DOUBLE, &cls);
    EXPECT_EQ(cls, H5T_FLOAT);
    std::int64_t bad = 0;
    for (std::int64_t j = 0; j < kNy; ++j)
      for (std::int64_t i = 0; i < kNx; ++i) bad += !same_bits(all[j * kNx + i], value(i, j, 3));
    EXPECT_EQ(bad, 0);
  }
}

TEST(FieldFile, WrittenOnNReadOnM) {
  SoloComm solo;
  const int size = world_size();
  // N ranks -> other decompositions on N ranks and on 1 rank.
  for (const Layout w : kLayouts) {
    const std::string path = scratch("n_to_m.h5");
    write_field(MPI_COMM_WORLD, path, world_box(w), 20);
    for (const Layout r : kLayouts)
      EXPECT_EQ(read_mismatches(MPI_COMM_WORLD, path, world_box(r), 20), 0)
          << "written " << static_cast<int>(w) << ", read " << static_cast<int>(r) << " on " << size;
    if (solo.comm != MPI_COMM_NULL) {
      EXPECT_EQ(read_mismatches(solo.comm, path, make_box(Layout::kWhole, 0, 1), 20), 0);
    }
    MPI_Barrier(MPI_COMM_WORLD);
  }
  // 1 rank -> N ranks.
  const std::string path = scratch("one_to_n.h5");
  if (solo.comm != MPI_COMM_NULL) write_field(solo.comm, path, make_box(Layout::kGrid, 0, 1), 21);
  MPI_Barrier(MPI_COMM_WORLD);
  for (const Layout r : kLayouts) EXPECT_EQ(read_mismatches(MPI_COMM_WORLD, path, world_box(r), 21), 0);
}

TEST(FieldFile, VectorAndInt32) {
  const std::string path = scratch("vector.h5");
  const Box box = world_box(Layout::kGrid);
  Padded ux(box), uy(box);
  ux.fill(1);
  uy.fill(2);
  const std::ptrdiff_t istride = box.xm + 1;
  std::vector<std::int32_t> mask(static_cast<std::size_t>(std::max<std::int64_t>(box.ym * istride, 1)));
  for (std::int64_t j = 0; j < box.ym; ++j)
    for (std::int64_t i = 0; i < box.xm; ++i) mask[j * istride + i] = ivalue(box.xs + i, box.ys + j);
  {
    FieldFile file = FieldFile::create(MPI_COMM_WORLD, path, box);
    file.write_vector2("u", ux.view(), uy.view());
    file.write_int32("mask", mask.data(), istride);
    file.write_scalar("groups/deep/rho", ux.view());  // intermediate groups are created
    EXPECT_TRUE(file.has_dataset("u"));
    EXPECT_TRUE(file.has_dataset("groups/deep/rho"));
    EXPECT_FALSE(file.has_dataset("groups/none/rho"));
    EXPECT_FALSE(file.has_dataset("v"));
    EXPECT_THROW(file.write_scalar("u", ux.view()), IoError);  // exists already
  }
  {
    const FieldFile file = FieldFile::open(MPI_COMM_WORLD, path, box);
    Padded back(box);
    EXPECT_THROW(file.read_scalar("u", back.mut()), IoError);  // shape (ny, nx, 3)
    file.read_scalar("groups/deep/rho", back.mut());
    EXPECT_EQ(total(MPI_COMM_WORLD, back.mismatches(1)), 0);
  }
  if (world_rank() == 0) {
    ASSERT_EQ(dataset_shape(path, "u"), (std::vector<hsize_t>{kNy, kNx, 3}));
    ASSERT_EQ(dataset_shape(path, "mask"), (std::vector<hsize_t>{kNy, kNx}));
    H5T_class_t cls;
    const auto u = read_whole<double>(path, "u", H5T_NATIVE_DOUBLE, &cls);
    std::int64_t bad = 0;
    for (std::int64_t j = 0; j < kNy; ++j)
      for (std::int64_t i = 0; i < kNx; ++i) {
        const double* c = &u[3 * (j * kNx + i)];
        bad += !same_bits(c[0], value(i, j, 1)) + !same_bits(c[1], value(i, j, 2)) + !same_bits(c[2], 0.0);
      }
    EXPECT_EQ(bad, 0);
    const auto m = read_whole<std::int32_t>(path, "mask", H5T_NATIVE_INT32, &cls);
    EXPECT_EQ(cls, H5T_INTEGER);
    bad = 0;
    for (std::int64_t j = 0; j < kNy; ++j)
      for (std::int64_t i = 0; i < kNx; ++i) bad += m[j * kNx + i] != ivalue(i, j);
    EXPECT_EQ(bad, 0);
  }
}

TEST(FieldFile, Attributes) {
  const std::string path = scratch("attrs.h5");
  const Box box = world_box(Layout::kColumnsSkewed);
  std::string big(200000, 'x');
  for (std::size_t k = 0; k < big.size(); k += 97) big[k] = '\n';
  const std::string utf8 = "\xce\xbd = 1.5e-6 m\xc2\xb2/s, \"quoted\" \\ tab\t";
  {
    Padded p(box);
    p.fill(0);
    FieldFile file = FieldFile::create(MPI_COMM_WORLD, path, box);
    file.write_scalar("rho", p.view());
    file.set_attribute("/", "h", 0.1);
    file.set_attribute("/", "steps", std::int64_t{-1234567890123});
    file.set_attribute("/", "big", big);
    file.set_attribute("/", "utf8", utf8);
    file.set_attribute("/", "empty", std::string());
    file.set_attribute("rho", "units", "kg/m^3");
    file.set_attribute("rho", "scale", 2.5);
    file.set_attribute("rho", "count", 42);  // int
    file.set_attribute("rho", "cells", std::size_t{851});
    file.set_attribute("/", "h", 0.2);                    // replaced
    file.set_attribute("rho", "units", std::int64_t{7});  // replaced by another kind
    EXPECT_THROW(file.set_attribute("missing", "a", 1.0), IoError);
    EXPECT_EQ(file.attribute_real("/", "h"), 0.2);
  }
  if (world_rank() == 0) {  // a fixed-length string, as other tools write them
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, 8);
    H5Tset_strpad(type, H5T_STR_NULLPAD);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attr =
        H5Acreate_by_name(f, "rho", "fixed", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const char text[8] = {'a', 'b', 'c'};
    EXPECT_GE(H5Awrite(attr, type, text), 0);
    H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
    H5Fclose(f);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  const FieldFile file = FieldFile::open(MPI_COMM_WORLD, path, box);
  EXPECT_EQ(file.attribute_string("rho", "fixed"), "abc");
  EXPECT_EQ(file.attribute_real("/", "h"), 0.2);
  EXPECT_EQ(file.attribute_int("/", "steps"), -1234567890123);
  EXPECT_EQ(file.attribute_real("/", "steps"), -1234567890123.0);
  EXPECT_EQ(file.attribute_string("/", "big"), big);
  EXPECT_EQ(file.attribute_string("/", "utf8"), utf8);
  EXPECT_EQ(file.attribute_string("/", "empty"), "");
  EXPECT_EQ(file.attribute_int("rho", "units"), 7);
  EXPECT_EQ(file.attribute_real("rho", "scale"), 2.5);
  EXPECT_EQ(file.attribute_int("rho", "count"), 42);
  EXPECT_EQ(file.attribute_int("rho", "cells"), 851);
  EXPECT_TRUE(file.has_attribute("/", "big"));
  EXPECT_FALSE(file.has_attribute("/", "nothing"));
  EXPECT_THROW(file.attribute_real("/", "nothing"), IoError);
  EXPECT_THROW(file.attribute_int("/", "h"), IoError);
  EXPECT_THROW(file.attribute_string("/", "h"), IoError);
  EXPECT_THROW(file.attribute_real("/", "utf8"), IoError);
  EXPECT_THROW(file.attribute_real("missing", "h"), IoError);
  EXPECT_THROW(file.has_attribute("missing", "h"), IoError);
}

TEST(FieldFile, FailuresAreIoErrorsNamingThePath) {
  const Box box = world_box(Layout::kGrid);
  const std::string nodir = scratch("no/such/dir/x.h5");
  try {
    FieldFile::create(MPI_COMM_WORLD, nodir, box);
    ADD_FAILURE() << "create in a missing directory succeeded";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(nodir), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("create"), std::string::npos) << e.what();
    EXPECT_EQ(e.code(), bplbm::core::ExitCode::kIoFailure);
  }
  EXPECT_THROW(FieldFile::open(MPI_COMM_WORLD, scratch("missing.h5"), box), IoError);
  const std::string text = scratch("not_hdf5.h5");
  if (world_rank() == 0) spit(text, "this is not HDF5\n");
  MPI_Barrier(MPI_COMM_WORLD);
  EXPECT_THROW(FieldFile::open(MPI_COMM_WORLD, text, box), IoError);

  const std::string path = scratch("errors.h5");
  write_field(MPI_COMM_WORLD, path, box, 5);
  Padded p(box);
  FieldFile file = FieldFile::open(MPI_COMM_WORLD, path, box);
  EXPECT_THROW(file.read_scalar("nope", p.mut()), IoError);
  try {
    Box other = {kNx + 1, kNy, 0, 0, 0, 0};
    if (world_rank() == 0) other.xm = kNx + 1, other.ym = kNy;
    Padded r(other);
    const FieldFile wrong = FieldFile::open(MPI_COMM_WORLD, path, other);
    wrong.read_scalar("rho", r.mut());
    ADD_FAILURE() << "read with the wrong lattice size succeeded";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("shape"), std::string::npos) << e.what();
  }
  EXPECT_THROW(file.set_attribute("/", "a", 1.0), IoError);  // read-only
  // Boxes that do not tile the lattice are refused on every rank.
  Box gap = box;
  if (world_rank() == 0) gap.xm = 0;
  EXPECT_THROW(FieldFile::open(MPI_COMM_WORLD, path, gap), std::invalid_argument);
  Box outside = box;
  if (world_rank() == 0) outside.xs = kNx;
  EXPECT_THROW(FieldFile::open(MPI_COMM_WORLD, path, outside), std::invalid_argument);
}

TEST(FieldFile, MoveAndClose) {
  const std::string path = scratch("move.h5");
  const Box box = world_box(Layout::kRowsSkewed);
  Padded p(box);
  p.fill(8);
  FieldFile a = FieldFile::create(MPI_COMM_WORLD, path, box);
  FieldFile b = std::move(a);
  EXPECT_FALSE(a.is_open());
  b.write_scalar("rho", p.view());
  b.close();
  EXPECT_FALSE(b.is_open());
  EXPECT_THROW(b.write_scalar("x", p.view()), std::logic_error);
  EXPECT_EQ(read_mismatches(MPI_COMM_WORLD, path, world_box(Layout::kGrid), 8), 0);
}

// ---- checkpoints ------------------------------------------------------------------------------------------

struct Populations {
  std::vector<Padded> f;
  explicit Populations(const Box& box) {
    for (int q = 0; q < 9; ++q) f.emplace_back(box);
  }
  std::array<LocalField, 9> views() const {
    std::array<LocalField, 9> v{};
    for (int q = 0; q < 9; ++q) v[q] = f[q].view();
    return v;
  }
  std::array<LocalFieldMut, 9> muts() {
    std::array<LocalFieldMut, 9> v{};
    for (int q = 0; q < 9; ++q) v[q] = f[q].mut();
    return v;
  }
  std::int64_t mismatches(int seed) const {
    std::int64_t bad = 0;
    for (int q = 0; q < 9; ++q) bad += f[q].mismatches(seed + q);
    return bad;
  }
};

const CheckpointHeader kHeader{123456789, 0.1 + 0.2, "[run]\nname = \"cav\xc3\xa9 \\\\ test\"\n# end\n", kNx,
                               kNy};

void write_test_checkpoint(MPI_Comm comm, const std::string& path, const Box& box, int seed) {
  Populations pop(box);
  for (int q = 0; q < 9; ++q) pop.f[q].fill(seed + q);
  write_checkpoint(comm, path, box, kHeader, pop.views());
}

TEST(Checkpoint, RoundTripOnAnyDecomposition) {
  const std::string path = scratch("checkpoint.h5");
  SoloComm solo;
  write_test_checkpoint(MPI_COMM_WORLD, path, world_box(Layout::kStripThenColumns), 100);
  write_test_checkpoint(MPI_COMM_WORLD, path, world_box(Layout::kGrid), 200);  // replaces the first
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));

  const CheckpointHeader h = read_checkpoint_header(MPI_COMM_WORLD, path);
  EXPECT_EQ(h.step, kHeader.step);
  EXPECT_TRUE(same_bits(h.time_s, kHeader.time_s));
  EXPECT_EQ(h.config_text, kHeader.config_text);
  EXPECT_EQ(h.nx, kNx);
  EXPECT_EQ(h.ny, kNy);
  for (const Layout r : kLayouts) {
    Populations pop(world_box(r));
    read_checkpoint_populations(MPI_COMM_WORLD, path, world_box(r), pop.muts());
    EXPECT_EQ(total(MPI_COMM_WORLD, pop.mismatches(200)), 0) << "layout " << static_cast<int>(r);
  }
  if (solo.comm != MPI_COMM_NULL) {
    const Box whole = make_box(Layout::kWhole, 0, 1);
    Populations pop(whole);
    read_checkpoint_populations(solo.comm, path, whole, pop.muts());
    EXPECT_EQ(pop.mismatches(200), 0);
    EXPECT_EQ(read_checkpoint_header(solo.comm, path).config_text, kHeader.config_text);
    write_test_checkpoint(solo.comm, scratch("checkpoint1.h5"), whole, 300);  // 1 rank -> N ranks
  }
  MPI_Barrier(MPI_COMM_WORLD);
  Populations pop(world_box(Layout::kEmptyFirst));
  read_checkpoint_populations(MPI_COMM_WORLD, scratch("checkpoint1.h5"), world_box(Layout::kEmptyFirst),
                              pop.muts());
  EXPECT_EQ(total(MPI_COMM_WORLD, pop.mismatches(300)), 0);
}

TEST(Checkpoint, RejectsOtherFiles) {
  const Box box = world_box(Layout::kGrid);
  const std::string plain = scratch("plain.h5");
  write_field(MPI_COMM_WORLD, plain, box, 1);
  try {
    read_checkpoint_header(MPI_COMM_WORLD, plain);
    ADD_FAILURE() << "a plain field file passed as a checkpoint";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("not a bplbm checkpoint"), std::string::npos) << e.what();
  }
  Populations pop(box);
  EXPECT_THROW(read_checkpoint_populations(MPI_COMM_WORLD, plain, box, pop.muts()), IoError);
  EXPECT_THROW(read_checkpoint_header(MPI_COMM_WORLD, scratch("none.h5")), IoError);
  const std::string text = scratch("text.h5");
  if (world_rank() == 0) spit(text, "nx = 3\n");
  MPI_Barrier(MPI_COMM_WORLD);
  EXPECT_THROW(read_checkpoint_header(MPI_COMM_WORLD, text), IoError);

  const std::string path = scratch("checkpoint_size.h5");
  write_test_checkpoint(MPI_COMM_WORLD, path, box, 7);
  Box bigger = {kNx, kNy + 1, 0, 0, 0, 0};
  if (world_rank() == 0) bigger.xm = kNx, bigger.ym = kNy + 1;
  Populations wrong(bigger);
  EXPECT_THROW(read_checkpoint_populations(MPI_COMM_WORLD, path, bigger, wrong.muts()), IoError);
  EXPECT_THROW(write_checkpoint(MPI_COMM_WORLD, scratch("bad_dir/c.h5"), box, kHeader, pop.views()), IoError);
}

// ---- XDMF -------------------------------------------------------------------------------------------------

struct HdfItem {
  std::string dims, file, dataset;
};

/// Every DataItem with Format="HDF" in `xml` (a tiny tag scan of the writer's own format).
std::vector<HdfItem> hdf_items(const std::string& xml) {
  std::vector<HdfItem> items;
  for (std::size_t pos = 0; (pos = xml.find("<DataItem ", pos)) != std::string::npos; ++pos) {
    const std::size_t close = xml.find('>', pos);
    const std::string tag = xml.substr(pos, close - pos);
    if (tag.find("Format=\"HDF\"") == std::string::npos) continue;
    const std::size_t d = tag.find("Dimensions=\"") + 12;
    const std::string ref = xml.substr(close + 1, xml.find("</DataItem>", close) - close - 1);
    const std::size_t colon = ref.find(':');
    items.push_back({tag.substr(d, tag.find('"', d) - d), ref.substr(0, colon), ref.substr(colon + 1)});
  }
  return items;
}

std::string dims_text(const std::vector<hsize_t>& shape) {
  std::string s;
  for (std::size_t k = 0; k < shape.size(); ++k) {
    if (k) s += " ";
    s += std::to_string(shape[k]);
  }
  return s;
}

TEST(Xdmf, IndexRefersToExistingDatasets) {
  const std::string sub = scratch("xdmf");
  if (world_rank() == 0) std::filesystem::create_directories(sub + "/fields");
  MPI_Barrier(MPI_COMM_WORLD);
  const Box box = world_box(Layout::kStripThenColumns);
  Padded p(box);
  p.fill(0);
  std::vector<std::int32_t> mask(static_cast<std::size_t>(std::max<std::int64_t>(box.xm * box.ym, 1)), 1);
  for (int n = 0; n < 2; ++n) {
    FieldFile file = FieldFile::create(MPI_COMM_WORLD, sub + "/fields/out_" + std::to_string(n) + ".h5", box);
    file.write_scalar("rho", p.view());
    file.write_vector2("u", p.view(), p.view());
    file.write_int32("mask", mask.data(), box.xm);
  }
  if (world_rank() != 0) return;
  const std::string xmf = sub + "/fields.xmf";
  const std::vector<XdmfField> fields = {
      {"density", "rho", false}, {"velocity", "/u", true}, {"solid", "mask", false, true}};
  XdmfSeries series(xmf, kNx, kNy, 0.25);
  series.add(0.0, "fields/out_0.h5", fields);
  series.add(1.5e-3, "fields/out_1.h5", fields);
  EXPECT_FALSE(std::filesystem::exists(xmf + ".tmp"));
  const std::string xml = slurp(xmf);
  EXPECT_NE(xml.find("Version=\"3.0\""), std::string::npos);
  EXPECT_NE(xml.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_NE(xml.find("<Time Value=\"0.0015\"/>"), std::string::npos);
  EXPECT_NE(xml.find("TopologyType=\"3DCoRectMesh\" Dimensions=\"1 23 37\""), std::string::npos);
  EXPECT_NE(xml.find("Format=\"XML\">0 0.125 0.125</DataItem>"), std::string::npos);
  EXPECT_NE(xml.find("Format=\"XML\">0.25 0.25 0.25</DataItem>"), std::string::npos);
  EXPECT_NE(xml.find("NumberType=\"Int\" Precision=\"4\""), std::string::npos);
  const std::vector<HdfItem> items = hdf_items(xml);
  ASSERT_EQ(items.size(), 6u);
  for (const HdfItem& item : items) {
    EXPECT_EQ(dims_text(dataset_shape(sub + "/" + item.file, item.dataset)), item.dims)
        << item.file << ":" << item.dataset;
  }
  EXPECT_EQ(items[1].dims, "23 37 3");
  EXPECT_EQ(items[5].file, "fields/out_1.h5");

  // Restart at t = 1e-3: the second output is dropped, the index is rebuilt identically.
  XdmfSeries again(xmf, kNx, kNy, 0.25);
  EXPECT_EQ(again.load_existing(1e-3), 1u);
  again.add(1.5e-3, "fields/out_1.h5", fields);
  EXPECT_EQ(slurp(xmf), xml);
  XdmfSeries other_lattice(xmf, kNx + 1, kNy, 0.25);
  EXPECT_THROW(other_lattice.load_existing(1.0), IoError);
  XdmfSeries fresh(sub + "/none.xmf", kNx, kNy, 0.25);
  EXPECT_EQ(fresh.load_existing(1.0), 0u);
  XdmfSeries bad(sub + "/no/dir/f.xmf", kNx, kNy, 0.25);
  EXPECT_THROW(bad.add(0.0, "x.h5", fields), IoError);
  EXPECT_EQ(bad.size(), 0u);
}

/// Prints failures of non-root ranks (whose normal GoogleTest output is suppressed).
class RankFailurePrinter : public ::testing::EmptyTestEventListener {
 public:
  explicit RankFailurePrinter(int rank) : rank_(rank) {}
  void OnTestPartResult(const ::testing::TestPartResult& r) override {
    if (r.failed())
      std::cerr << "[rank " << rank_ << "] " << (r.file_name() ? r.file_name() : "?") << ":"
                << r.line_number() << ": " << r.summary() << std::endl;
  }

 private:
  int rank_;
};

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  const int rank = world_rank();
  auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
  if (rank != 0) {
    delete listeners.Release(listeners.default_result_printer());
    listeners.Append(new RankFailurePrinter(rank));
  }
  // Scratch directory: made by rank 0 (under $BPLBM_TEST_TMPDIR, else the system temp dir; it must be visible
  // to all ranks), broadcast to the others, removed at the end unless $BPLBM_KEEP_TEST_FILES is set.
  std::string dir;
  if (rank == 0) {
    const char* base = std::getenv("BPLBM_TEST_TMPDIR");
    std::string templ = (base ? std::string(base) : std::filesystem::temp_directory_path().string()) +
                        "/bplbm_io_test_XXXXXX";
    if (mkdtemp(templ.data()) != nullptr) dir = templ;
  }
  int length = static_cast<int>(dir.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (length == 0) {
    if (rank == 0) std::cerr << "cannot create a scratch directory" << std::endl;
    MPI_Finalize();
    return 1;
  }
  dir.resize(static_cast<std::size_t>(length));
  MPI_Bcast(dir.data(), length, MPI_CHAR, 0, MPI_COMM_WORLD);
  g_dir = dir;

  int result = RUN_ALL_TESTS();
  MPI_Allreduce(MPI_IN_PLACE, &result, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (rank == 0) {
    if (std::getenv("BPLBM_KEEP_TEST_FILES") == nullptr)
      std::filesystem::remove_all(dir);
    else
      std::cout << "test files kept in " << dir << std::endl;
  }
  MPI_Finalize();
  return result;
}
