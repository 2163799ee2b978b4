// Serial tests of the io module (one process, no MPI ranks): summary.json, series.csv, the XDMF indexes
// of fields and particles (their text byte for byte as this code writes it, and their restart), the
// serial HDF5 files (array groups, particle files) and the HDF5 handle. The parallel field files and
// checkpoints are tested in tests/mpi/test_io.cpp.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <stdlib.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../text_files.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/io/array_group.hpp"
#include "bplbm/io/digest.hpp"
#include "bplbm/io/hdf5.hpp"
#include "bplbm/io/particle_file.hpp"
#include "bplbm/io/series.hpp"
#include "bplbm/io/summary.hpp"
#include "bplbm/io/xdmf.hpp"

namespace {

using bplbm::core::IoError;
using namespace bplbm::io;

/// A fresh scratch directory under $BPLBM_TEST_TMPDIR (else the system temp dir), removed at the end
/// unless $BPLBM_KEEP_TEST_FILES is set.
class Scratch {
 public:
  Scratch() {
    const char* base = std::getenv("BPLBM_TEST_TMPDIR");
    std::string templ = (base ? std::string(base) : std::filesystem::temp_directory_path().string()) +
                        "/bplbm_io_unit_XXXXXX";
    if (mkdtemp(templ.data()) == nullptr) throw std::runtime_error("cannot create a scratch directory");
    dir_ = templ;
  }
  ~Scratch() {
    if (std::getenv("BPLBM_KEEP_TEST_FILES") == nullptr) std::filesystem::remove_all(dir_);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  std::string operator()(const std::string& name) const { return dir_ + "/" + name; }

 private:
  std::string dir_;
};

using bplbm::testing::slurp;
using bplbm::testing::spit;

// ---- summary.json and series.csv ----------------------------------------------------------------------

TEST(Summary, OrderedEscapedRoundTripNumbers) {
  const Scratch scratch;
  Summary s;
  s.set("status", "done");
  s.set("steps", std::int64_t{1000});
  s.set("mass_drift", 0.1 + 0.2);
  s.set("bad", std::nan(""));
  s.set("inf", -HUGE_VAL);
  s.set("text", std::string("a\"b\\c\nd\te\x01 \xc3\xa9"));
  s.set("ranks", 3);
  s.set("converged", true);
  s.set("steps", std::int64_t{2000});  // keeps its place
  EXPECT_TRUE(s.has("bad"));
  EXPECT_FALSE(s.has("nope"));
  const std::string expected =
      "{\n  \"status\": \"done\",\n  \"steps\": 2000,\n  \"mass_drift\": 0.30000000000000004,\n"
      "  \"bad\": null,\n  \"inf\": null,\n  \"text\": \"a\\\"b\\\\c\\nd\\te\\u0001 \xc3\xa9\",\n"
      "  \"ranks\": 3,\n  \"converged\": true\n}\n";
  EXPECT_EQ(s.to_json(), expected);
  const std::string path = scratch("summary.json");
  s.write(path);
  EXPECT_EQ(slurp(path), expected);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  EXPECT_EQ(Summary().to_json(), "{}\n");
  EXPECT_THROW(s.write(scratch("no/dir/summary.json")), IoError);
}

TEST(SeriesCsv, HeaderRowsAppendAndRestart) {
  const Scratch scratch;
  const std::string path = scratch("series.csv");
  SeriesCsv csv;
  EXPECT_FALSE(csv.is_open());
  csv.open(path, {"t_s", "step", "ke"});
  EXPECT_TRUE(csv.is_open());
  csv.row({0.0, 0, 0.1});
  EXPECT_EQ(slurp(path), "t_s,step,ke\n0,0,0.10000000000000001\n");  // flushed per row
  csv.row({1e-3, 10, std::nan("")});
  csv.row({2e-3, 20, HUGE_VAL});
  EXPECT_THROW(csv.row({1.0}), std::logic_error);
  csv.close();
  const std::string three = "t_s,step,ke\n0,0,0.10000000000000001\n0.001,10,nan\n0.002,20,inf\n";
  EXPECT_EQ(slurp(path), three);

  SeriesCsv more;
  more.open_append(path, {"t_s", "step", "ke"});
  more.row({3e-3, 30, -1.5});
  more.close();
  EXPECT_EQ(slurp(path), three + "0.0030000000000000001,30,-1.5\n");
  EXPECT_THROW(more.open_append(path, {"t_s", "step"}), bplbm::core::InputError);  // other columns: exit 2
  EXPECT_FALSE(more.is_open());

  // A crash left a partial line; the restart from t = 1e-3 drops it and the later rows.
  spit(path, three + "0.0030000000000000001,3");
  more.open_append(path, {"t_s", "step", "ke"}, 1e-3);
  more.row({2e-3, 20, 5});
  more.close();
  EXPECT_EQ(slurp(path), "t_s,step,ke\n0,0,0.10000000000000001\n0.001,10,nan\n0.002,20,5\n");

  const std::string fresh = scratch("fresh.csv");
  more.open_append(fresh, {"a,b", "c"});  // missing file: like open()
  more.row({1, 2});
  more.close();
  EXPECT_EQ(slurp(fresh), "\"a,b\",c\n1,2\n");
  EXPECT_THROW(more.open(scratch("no/dir/s.csv"), {"a"}), IoError);
  SeriesCsv closed;
  EXPECT_THROW(closed.row({}), std::logic_error);
}

// ---- XDMF ------------------------------------------------------------------------------------------------

// What XdmfSeries and ParticleXdmfSeries wrote before they shared one writer; ParaView, tools/check-xdmf
// and the regression tests read these bytes.
const char* const kFieldIndex =
    "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    "<Xdmf xmlns:xi=\"http://www.w3.org/2001/XInclude\" Version=\"3.0\">\n"
    "  <Domain>\n"
    "    <Grid Name=\"fields\" GridType=\"Collection\" CollectionType=\"Temporal\">\n"
    "      <Grid Name=\"output_0\" GridType=\"Uniform\">\n"
    "        <Time Value=\"0.25\"/>\n"
    "        <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"1 3 4\"/>\n"
    "        <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
    "          <DataItem Name=\"Origin\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format"
    "=\"XML\">0 0.25 0.25</DataItem>\n"
    "          <DataItem Name=\"Spacing\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Forma"
    "t=\"XML\">0.5 0.5 0.5</DataItem>\n"
    "        </Geometry>\n"
    "        <Attribute Name=\"density\" AttributeType=\"Scalar\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"3 4\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">out/f"
    "&amp;&lt;0&gt;.h5:/rho</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"u &quot;x&quot;\" AttributeType=\"Vector\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"3 4 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">out"
    "/f&amp;&lt;0&gt;.h5:/u</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"solid\" AttributeType=\"Scalar\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"3 4\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">out/f&a"
    "mp;&lt;0&gt;.h5:/mask</DataItem>\n"
    "        </Attribute>\n"
    "      </Grid>\n"
    "    </Grid>\n"
    "  </Domain>\n"
    "</Xdmf>\n";

const char* const kParticleIndex =
    "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    "<Xdmf xmlns:xi=\"http://www.w3.org/2001/XInclude\" Version=\"3.0\">\n"
    "  <Domain>\n"
    "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n"
    "      <Grid Name=\"particles_0\" GridType=\"Uniform\">\n"
    "        <Time Value=\"0.33333333333333331\"/>\n"
    "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"3\" NodesPerElement=\"1\">\n"
    "          <DataItem Dimensions=\"3\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">p-1.h5:/p"
    "oint_index</DataItem>\n"
    "        </Topology>\n"
    "        <Geometry GeometryType=\"XYZ\">\n"
    "          <DataItem Dimensions=\"3 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-1.h"
    "5:/position</DataItem>\n"
    "        </Geometry>\n"
    "        <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"3\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">p-1.h5:/i"
    "d</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"3 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-1.h"
    "5:/velocity</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"angular_velocity\" AttributeType=\"Scalar\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-1.h5:"
    "/angular_velocity</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-1.h5:"
    "/radius</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"force\" AttributeType=\"Vector\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"3 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-1.h"
    "5:/force</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"external_force\" AttributeType=\"Vector\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"3 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-1.h"
    "5:/external_force</DataItem>\n"
    "        </Attribute>\n"
    "      </Grid>\n"
    "      <Grid Name=\"particles_1\" GridType=\"Uniform\">\n"
    "        <Time Value=\"0.5\"/>\n"
    "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"2\" NodesPerElement=\"1\">\n"
    "          <DataItem Dimensions=\"2\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">p-2.h5:/p"
    "oint_index</DataItem>\n"
    "        </Topology>\n"
    "        <Geometry GeometryType=\"XYZ\">\n"
    "          <DataItem Dimensions=\"2 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-2.h"
    "5:/position</DataItem>\n"
    "        </Geometry>\n"
    "        <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"2\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">p-2.h5:/i"
    "d</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"2 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-2.h"
    "5:/velocity</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"angular_velocity\" AttributeType=\"Scalar\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"2\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-2.h5:"
    "/angular_velocity</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"2\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-2.h5:"
    "/radius</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"force\" AttributeType=\"Vector\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"2 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-2.h"
    "5:/force</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"external_force\" AttributeType=\"Vector\" Center=\"Node\">\n"
    "          <DataItem Dimensions=\"2 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-2.h"
    "5:/external_force</DataItem>\n"
    "        </Attribute>\n"
    "      </Grid>\n"
    "    </Grid>\n"
    "    <Grid Name=\"bonds\" GridType=\"Collection\" CollectionType=\"Temporal\">\n"
    "      <Grid Name=\"bonds_1\" GridType=\"Uniform\">\n"
    "        <Time Value=\"0.5\"/>\n"
    "        <Topology TopologyType=\"Polyline\" NumberOfElements=\"1\" NodesPerElement=\"2\">\n"
    "          <DataItem Dimensions=\"1 2\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">p-2.h5:"
    "/bond_lines</DataItem>\n"
    "        </Topology>\n"
    "        <Geometry GeometryType=\"XYZ\">\n"
    "          <DataItem Dimensions=\"2 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-2.h"
    "5:/position</DataItem>\n"
    "        </Geometry>\n"
    "        <Attribute Name=\"bond_normal_force\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
    "          <DataItem Dimensions=\"1\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">p-2.h5:"
    "/bond_normal_force</DataItem>\n"
    "        </Attribute>\n"
    "        <Attribute Name=\"bond_state\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
    "          <DataItem Dimensions=\"1\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">p-2.h5:/b"
    "ond_state</DataItem>\n"
    "        </Attribute>\n"
    "      </Grid>\n"
    "    </Grid>\n"
    "  </Domain>\n"
    "</Xdmf>\n";

const std::vector<XdmfField> kFields = {
    {"density", "rho", false}, {"u \"x\"", "/u", true}, {"solid", "mask", false, true}};

TEST(Xdmf, FieldIndexTextIsStable) {
  const Scratch scratch;
  const std::string xmf = scratch("fields.xmf");
  XdmfSeries series(xmf, 4, 3, 0.5);
  series.add(0.25, "out/f&<0>.h5", kFields);
  EXPECT_EQ(slurp(xmf), kFieldIndex);
  EXPECT_EQ(series.size(), 1u);
  // A restart before the output drops it; one after keeps it, names and references unescaped and escaped
  // again identically.
  XdmfSeries before(xmf, 4, 3, 0.5);
  EXPECT_EQ(before.load_existing(0.125), 0u);
  XdmfSeries after(xmf, 4, 3, 0.5);
  EXPECT_EQ(after.load_existing(0.25), 1u);
  after.add(0.5, "out/f1.h5", kFields);
  const std::string two = slurp(xmf);
  EXPECT_EQ(two.substr(0, two.find("      <Grid Name=\"output_1\"")),
            std::string(kFieldIndex).substr(0, std::string(kFieldIndex).find("    </Grid>\n  </Domain>")));
  XdmfSeries again(xmf, 4, 3, 0.5);
  EXPECT_EQ(again.load_existing(0.3), 1u);
  again.add(0.5, "out/f1.h5", kFields);
  EXPECT_EQ(slurp(xmf), two);
  EXPECT_THROW(XdmfSeries(xmf, 4, 3, 0.5).add(1.0, "x.h5", {{"v", "v", true, true}}), std::invalid_argument);
  EXPECT_EQ(slurp(xmf), two);
}

TEST(Xdmf, ParticleIndexTextIsStable) {
  const Scratch scratch;
  const std::string xmf = scratch("particles.xmf");
  ParticleXdmfSeries series(xmf);
  series.add(1.0 / 3, "p-1.h5", 3, 0);
  series.add(0.5, "p-2.h5", 2, 1);
  EXPECT_EQ(slurp(xmf), kParticleIndex);
  // Restart at t = 0.4: the second output (and with it the bonds collection) goes, and comes back as it was.
  ParticleXdmfSeries again(xmf);
  EXPECT_EQ(again.load_existing(0.4), 1u);
  again.add(0.5, "p-2.h5", 2, 1);
  EXPECT_EQ(slurp(xmf), kParticleIndex);
  // Restart after both: the bond count of the second is read back too.
  ParticleXdmfSeries both(xmf);
  EXPECT_EQ(both.load_existing(1.0), 2u);
  both.add(0.75, "p-3.h5", 4, 0);
  const std::string three = slurp(xmf);
  EXPECT_NE(three.find("<Topology TopologyType=\"Polyline\" NumberOfElements=\"1\""), std::string::npos);
  EXPECT_NE(three.find("<Grid Name=\"particles_2\""), std::string::npos);
  EXPECT_EQ(three.find("<Grid Name=\"bonds_2\""), std::string::npos);
  ParticleXdmfSeries fresh(scratch("none.xmf"));
  EXPECT_EQ(fresh.load_existing(1.0), 0u);
  ParticleXdmfSeries bad(scratch("no/dir/p.xmf"));
  EXPECT_THROW(bad.add(0.0, "p.h5", 1, 0), IoError);
  EXPECT_EQ(bad.size(), 0u);
}

TEST(Xdmf, RestartRefusesOtherFiles) {
  const Scratch scratch;
  const std::string xmf = scratch("index.xmf");
  for (const char* text : {"not XML at all", "<?xml version=\"1.0\"?>\n<Other/>\n",
                           "<Xdmf>\n  <Domain>\n    <Grid Name=\"fields\">\n"}) {
    spit(xmf, text);
    try {
      XdmfSeries(xmf, 4, 3, 0.5).load_existing(1.0);
      ADD_FAILURE() << "parsed: " << text;
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find("cannot parse XDMF index '" + xmf + "'"), std::string::npos);
    }
    EXPECT_THROW(ParticleXdmfSeries(xmf).load_existing(1.0), IoError) << text;
  }
  spit(xmf, kFieldIndex);
  EXPECT_THROW(XdmfSeries(xmf, 5, 3, 0.5).load_existing(1.0), IoError);  // another lattice
  EXPECT_EQ(ParticleXdmfSeries(xmf).load_existing(1.0), 0u);             // no particle grids
  spit(xmf, kParticleIndex);
  EXPECT_EQ(XdmfSeries(xmf, 4, 3, 0.5).load_existing(1.0), 0u);  // no field grids
}

// ---- serial HDF5 files
// -------------------------------------------------------------------------------------

/// Dataset `name` of `path`: its shape and its values as doubles.
std::pair<std::vector<hsize_t>, std::vector<double>> dataset(const std::string& path,
                                                             const std::string& name) {
  const hdf5::Handle file = hdf5::open_file(path, H5F_ACC_RDONLY, H5P_DEFAULT, "open");
  const hdf5::Handle set =
      hdf5::make(H5Dopen2(file.get(), name.c_str(), H5P_DEFAULT), hdf5::Kind::kDataset, path, "open " + name);
  const hdf5::Handle space = hdf5::make(H5Dget_space(set.get()), hdf5::Kind::kDataspace, path, "space");
  std::vector<hsize_t> shape(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space.get())));
  H5Sget_simple_extent_dims(space.get(), shape.data(), nullptr);
  std::vector<double> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get())));
  if (!values.empty())
    hdf5::check(H5Dread(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), path,
                "read " + name);
  return {shape, values};
}

/// Fixed-length string attribute `name` of object `object` in `path`.
std::string text_attribute(const std::string& path, const std::string& object, const std::string& name) {
  const hdf5::Handle file = hdf5::open_file(path, H5F_ACC_RDONLY, H5P_DEFAULT, "open");
  const hdf5::Handle attr =
      hdf5::make(H5Aopen_by_name(file.get(), object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT),
                 hdf5::Kind::kAttribute, path, "open " + name);
  const hdf5::Handle type = hdf5::make(H5Aget_type(attr.get()), hdf5::Kind::kDatatype, path, "type");
  std::string value(H5Tget_size(type.get()), '?');
  hdf5::check(H5Aread(attr.get(), type.get(), value.data()), path, "read " + name);
  return value;
}

TEST(ArrayGroup, RoundTripOnOneRank) {
  const Scratch scratch;
  const std::string path = scratch("state.h5");
  ArrayGroup root;
  root.int_scalars = {{"format_version", 1}};
  root.real_scalars = {{"time_s", 0.1 + 0.2}};
  create_attribute_file(path, {{"format", "bplbm-checkpoint"}, {"empty", ""}}, root);
  ArrayGroup g;
  g.reals = {{"x", {1.5, -0.0, 1e-300}}, {"none", {}}};
  g.ints = {{"id", {7, -3, std::int64_t{1} << 62}}};
  g.real_scalars = {{"dt_s", 2.5e-7}};
  g.int_scalars = {{"step", -12}};
  write_array_group(path, "dem", g);
  EXPECT_TRUE(has_array_group(path, "dem"));
  EXPECT_FALSE(has_array_group(path, "lattice"));
  EXPECT_EQ(text_attribute(path, "/", "format"), "bplbm-checkpoint");
  EXPECT_EQ(text_attribute(path, "/", "empty"), std::string(1, '\0'));

  const ArrayGroup back = read_array_group(path, "dem");
  EXPECT_EQ(back.reals, g.reals);
  EXPECT_EQ(back.ints, g.ints);
  EXPECT_EQ(back.real_scalars, g.real_scalars);
  EXPECT_EQ(back.int_scalars, g.int_scalars);
  EXPECT_EQ(back.real("x")[2], 1e-300);
  EXPECT_EQ(back.integer("id")[2], std::int64_t{1} << 62);
  EXPECT_EQ(back.int_scalar("step"), -12);
  EXPECT_EQ(back.real_scalar("dt_s"), 2.5e-7);
  try {
    back.real("y");
    ADD_FAILURE() << "a missing array was found";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), "HDF5 file '" + path + "', group 'dem': no real array 'y'");
  }
  EXPECT_THROW(back.integer("x"), IoError);
  EXPECT_THROW(back.int_scalar("dt_s"), IoError);
  EXPECT_THROW(back.real_scalar("step"), IoError);

  try {
    read_array_group(path, "lattice");
    ADD_FAILURE() << "a missing group was read";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), "HDF5 file '" + path + "' has no group 'lattice'");
  }
  try {
    write_array_group(path, "dem", g);  // exists already
    ADD_FAILURE() << "a group was written twice";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("HDF5 file '" + path + "': cannot create group dem", 0), 0u)
        << e.what();
  }
  EXPECT_THROW(read_array_group(scratch("none.h5"), "dem"), IoError);
  EXPECT_THROW(write_array_group(scratch("none.h5"), "dem", g), IoError);
  EXPECT_THROW(create_attribute_file(scratch("no/dir/a.h5"), {}, root), IoError);
}

TEST(Digest, IndependentOfTheSplitAndOfTheOrder) {
  std::vector<double> v(1000);
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = std::sin(0.37 * static_cast<double>(k)) * 1e3;
  const std::uint64_t whole = digest_add(0, v.data(), v.size(), 0);
  // Three "ranks" of unequal size, added in reverse order.
  std::uint64_t split = digest_add(0, v.data() + 700, 300, 700);
  split = digest_add(split, v.data() + 1, 699, 1);
  split = digest_add(split, v.data(), 1, 0);
  EXPECT_EQ(split, whole);
  // Every single-bit flip of every element changes it (the term is a bijection of the bits).
  for (std::size_t k = 0; k < v.size(); k += 97)
    for (int bit = 0; bit < 64; ++bit) {
      std::vector<double> w = v;
      std::uint64_t bits = 0;
      std::memcpy(&bits, &w[k], sizeof bits);
      bits ^= std::uint64_t{1} << bit;
      std::memcpy(&w[k], &bits, sizeof bits);
      ASSERT_NE(digest_add(0, w.data(), w.size(), 0), whole) << "element " << k << ", bit " << bit;
    }
  // Swapping two different values changes it (the index enters every term).
  std::vector<double> swapped = v;
  std::swap(swapped[3], swapped[500]);
  EXPECT_NE(digest_add(0, swapped.data(), swapped.size(), 0), whole);
  EXPECT_EQ(digest_from_attribute(digest_to_attribute(whole)), whole);
}

TEST(ArrayGroup, DigestsAreCheckedOnRead) {
  const Scratch scratch;
  const std::string path = scratch("digest.h5");
  create_attribute_file(path, {}, ArrayGroup{});
  ArrayGroup g;
  g.reals = {{"x", {1.0, 2.0, 3.0}}};
  g.int_scalars = {{"step", 4}};
  write_array_group(path, "dem", g);
  EXPECT_EQ(read_array_group(path, "dem", true).reals, g.reals);
  EXPECT_EQ(read_array_group(path, "dem", true).int_scalars, g.int_scalars);  // the digest is not a scalar
  {  // change one value behind the writer's back
    const hdf5::Handle file = hdf5::open_file(path, H5F_ACC_RDWR, H5P_DEFAULT, "open");
    const hdf5::Handle set =
        hdf5::make(H5Dopen2(file.get(), "dem/x", H5P_DEFAULT), hdf5::Kind::kDataset, path, "open x");
    const double changed[3] = {1.0, 2.0, 3.0000000000000004};
    hdf5::check(H5Dwrite(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, changed), path,
                "write");
  }
  try {
    read_array_group(path, "dem");
    ADD_FAILURE() << "a changed dataset was read";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), "HDF5 file '" + path +
                                         "', group 'dem': dataset 'x' does not match its digest (the file is "
                                         "damaged)");
  }
  // A group without digests (written before them) reads unless they are required.
  {
    const hdf5::Handle file = hdf5::open_file(path, H5F_ACC_RDWR, H5P_DEFAULT, "open");
    const hdf5::Handle group =
        hdf5::make(H5Gcreate2(file.get(), "old", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), hdf5::Kind::kGroup,
                   path, "create old");
    const double y[2] = {5.0, 6.0};
    hdf5::write_dataset(group.get(), "y", H5T_NATIVE_DOUBLE, 2, 0, y, path);
  }
  EXPECT_EQ(read_array_group(path, "old").real("y")[1], 6.0);
  EXPECT_THROW(read_array_group(path, "old", true), IoError);
  EXPECT_EQ(array_group_names(path), (std::vector<std::string>{"dem", "old"}));
}

TEST(ParticleFile, DatasetsShapesAndUnits) {
  const Scratch scratch;
  ParticleFrame f;
  f.id = {4, 9};
  f.x = {0.1, 0.2};
  f.y = {0.3, 0.4};
  f.vx = {1, 2};
  f.vy = {3, 4};
  f.omega = {5, 6};
  f.radius = {0.01, 0.02};
  f.fx = {7, 8};
  f.fy = {9, 10};
  f.fx_ext = {11, 12};
  f.fy_ext = {13, 14};
  const std::string grains = scratch("grains.h5");
  write_particle_file(grains, f, 42, 0.5);
  EXPECT_EQ(dataset(grains, "position").first, (std::vector<hsize_t>{2, 3}));
  EXPECT_EQ(dataset(grains, "position").second, (std::vector<double>{0.1, 0.3, 0, 0.2, 0.4, 0}));
  EXPECT_EQ(dataset(grains, "external_force").second, (std::vector<double>{11, 13, 0, 12, 14, 0}));
  EXPECT_EQ(dataset(grains, "point_index").second, (std::vector<double>{0, 1}));
  EXPECT_EQ(dataset(grains, "id").first, (std::vector<hsize_t>{2}));
  EXPECT_EQ(text_attribute(grains, "velocity", "unit"), "m/s");
  EXPECT_EQ(text_attribute(grains, "angular_velocity", "unit"), "rad/s");
  const hdf5::Handle file = hdf5::open_file(grains, H5F_ACC_RDONLY, H5P_DEFAULT, "open");
  EXPECT_EQ(H5Lexists(file.get(), "bond_pairs", H5P_DEFAULT), 0);
  EXPECT_EQ(H5Aexists(file.get(), "step"), 1);
  EXPECT_EQ(H5Aexists_by_name(file.get(), "id", "unit", H5P_DEFAULT), 0);

  f.bond_a = {4};
  f.bond_b = {9};
  f.bond_index_a = {0};
  f.bond_index_b = {1};
  f.bond_normal_force = {-2.5};
  f.bond_state = {1};
  const std::string bonded = scratch("bonded.h5");
  write_particle_file(bonded, f, 43, 0.75);
  EXPECT_EQ(dataset(bonded, "bond_pairs").first, (std::vector<hsize_t>{1, 2}));
  EXPECT_EQ(dataset(bonded, "bond_pairs").second, (std::vector<double>{4, 9}));
  EXPECT_EQ(dataset(bonded, "bond_lines").second, (std::vector<double>{0, 1}));
  EXPECT_EQ(dataset(bonded, "bond_state").second, (std::vector<double>{1}));
  EXPECT_EQ(text_attribute(bonded, "bond_normal_force", "unit"), "N (positive in compression)");
  try {
    write_particle_file(scratch("no/dir/p.h5"), f, 1, 1.0);
    ADD_FAILURE() << "wrote into a missing directory";
  } catch (const IoError& e) {
    EXPECT_EQ(
        std::string(e.what()).rfind("HDF5 file '" + scratch("no/dir/p.h5") + "': cannot create the file", 0),
        0u)
        << e.what();
  }
}

TEST(Hdf5, HandleOwnsClosesAndMoves) {
  const Scratch scratch;
  const std::string path = scratch("handle.h5");
  hdf5::Handle file = hdf5::create_file(path, H5P_DEFAULT, "create");
  ASSERT_TRUE(file.valid());
  const hid_t id = file.get();
  hdf5::Handle moved = std::move(file);
  EXPECT_FALSE(file.valid());
  EXPECT_EQ(moved.get(), id);
  hdf5::Handle space(H5Screate(H5S_SCALAR), hdf5::Kind::kDataspace);
  const hid_t space_id = space.get();
  EXPECT_GT(H5Iis_valid(space_id), 0);
  space = hdf5::Handle();  // the move assignment closes what it held
  EXPECT_LE(H5Iis_valid(space_id), 0);
  EXPECT_EQ(moved.close(), 0);
  EXPECT_LE(H5Iis_valid(id), 0);
  EXPECT_EQ(moved.close(), 0);  // nothing left to close
  {
    const hdf5::Handle reopened = hdf5::open_file(path, H5F_ACC_RDWR, H5P_DEFAULT, "open");
    const hdf5::Handle group(H5Gcreate2(reopened.get(), "g", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                             hdf5::Kind::kGroup);
    EXPECT_TRUE(group.valid());
  }
  try {
    hdf5::open_file(scratch("missing.h5"), H5F_ACC_RDONLY, H5P_DEFAULT, "open it");
    ADD_FAILURE() << "opened a missing file";
  } catch (const IoError& e) {
    const std::string head = "HDF5 file '" + scratch("missing.h5") + "': cannot open it (";
    EXPECT_EQ(std::string(e.what()).rfind(head, 0), 0u) << e.what();  // with HDF5's reason
  }
  EXPECT_THROW(hdf5::check(-1, path, "x"), IoError);
  EXPECT_NO_THROW(hdf5::check(0, path, "x"));
  EXPECT_TRUE(hdf5::check_bool(1, path, "x"));
  EXPECT_FALSE(hdf5::check_bool(0, path, "x"));
  EXPECT_THROW(hdf5::check_bool(-1, path, "x"), IoError);
  EXPECT_THROW(hdf5::make(-1, hdf5::Kind::kFile, path, "x"), IoError);
}

}  // namespace
