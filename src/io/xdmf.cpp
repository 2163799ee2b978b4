// XDMF 3 indexes (see xdmf.hpp). The one XDMF writer: both series build an element tree of temporal
// collections and write it with xdmf_text(); on a restart Parser reads that text back into the same tree.
// Every index is rewritten whole and atomically (write_file_atomically) after each output.
#include "bplbm/io/xdmf.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "bplbm/core/error.hpp"
#include "bplbm/core/text.hpp"
#include "bplbm/io/root_write.hpp"
#include "bplbm/io/summary.hpp"

namespace bplbm::io {
namespace {

using core::TextSyntax;

// ---- element tree, its text and its parser ----------------------------------------------------------------

/// An XML element: its tag, its attributes in order, and either text (a DataItem's values or HDF5
/// reference) or child elements.
struct Element {
  std::string tag;
  std::vector<std::pair<std::string, std::string>> attributes;
  std::string text;
  std::vector<Element> children;

  /// The value of attribute `name`; std::runtime_error if there is none.
  const std::string& attribute(const std::string& name) const {
    for (const auto& [key, value] : attributes)
      if (key == name) return value;
    throw std::runtime_error(tag + " without " + name);
  }
  /// The first child with tag `name`; std::runtime_error if there is none.
  const Element& child(const std::string& name) const {
    for (const Element& c : children)
      if (c.tag == name) return c;
    throw std::runtime_error(tag + " without " + name);
  }
};

constexpr const char* kDeclaration = "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n";

/// Appends `e` one element a line, indented by two spaces a level: "<Tag a="v"/>" when it has neither text
/// nor children, "<Tag a="v">text</Tag>" with text, else the children between "<Tag a="v">" and "</Tag>".
void write_element(const Element& e, std::size_t depth, std::string& out) {
  out.append(2 * depth, ' ');
  out += "<" + e.tag;
  for (const auto& [key, value] : e.attributes)
    out += " " + key + "=\"" + core::escape(value, TextSyntax::kXml) + "\"";
  if (e.children.empty()) {
    out += e.text.empty() ? "/>\n" : ">" + core::escape(e.text, TextSyntax::kXml) + "</" + e.tag + ">\n";
    return;
  }
  out += ">\n";
  for (const Element& c : e.children) write_element(c, depth + 1, out);
  out.append(2 * depth, ' ');
  out += "</" + e.tag + ">\n";
}

/// The text of an XDMF 3 file whose domain holds `collections`.
std::string xdmf_text(std::vector<Element> collections) {
  const Element domain{"Domain", {}, "", std::move(collections)};
  const Element root{
      "Xdmf", {{"xmlns:xi", "http://www.w3.org/2001/XInclude"}, {"Version", "3.0"}}, "", {domain}};
  std::string out = kDeclaration;
  write_element(root, 0, out);
  return out;
}

/// Reads back what write_element writes (not general XML: no comments, CDATA or single quotes).
class Parser {
 public:
  explicit Parser(const std::string& text) : text_(text) {}

  /// The collections of the domain of an XDMF file written by xdmf_text().
  std::vector<Element> collections() {
    skip_space();
    if (text_.compare(pos_, 2, "<?") == 0) pos_ = until("?>") + 2;
    skip_space();
    const Element root = element();
    if (root.tag != "Xdmf") throw std::runtime_error("the root element is " + root.tag + ", not Xdmf");
    return root.child("Domain").children;
  }

 private:
  /// The element starting at pos_; pos_ ends after it.
  Element element() {
    expect("<");
    Element e;
    const std::size_t name_end = text_.find_first_of(" \t\r\n/>", pos_);
    e.tag = text_.substr(pos_, name_end - pos_);
    pos_ = name_end;
    while (true) {
      skip_space();
      if (consume("/>")) return e;
      if (consume(">")) break;
      const std::size_t eq = until("=\"");
      std::string key = text_.substr(pos_, eq - pos_);
      pos_ = eq + 2;
      const std::size_t end = until("\"");
      e.attributes.emplace_back(std::move(key), core::xml_unescape(text_.substr(pos_, end - pos_)));
      pos_ = end + 1;
    }
    while (true) {
      const std::size_t next = until("<");
      const std::string text = text_.substr(pos_, next - pos_);
      pos_ = next;
      if (text_.compare(pos_, 2, "</") != 0) {
        e.children.push_back(element());
        continue;
      }
      if (e.children.empty()) e.text = core::xml_unescape(text);
      expect("</" + e.tag + ">");
      return e;
    }
  }

  /// Where `s` next occurs from pos_; std::runtime_error if it does not.
  std::size_t until(const std::string& s) const {
    const std::size_t at = text_.find(s, pos_);
    if (at == std::string::npos)
      throw std::runtime_error("'" + s + "' missing after offset " + std::to_string(pos_));
    return at;
  }
  bool consume(const std::string& s) {
    if (text_.compare(pos_, s.size(), s) != 0) return false;
    pos_ += s.size();
    return true;
  }
  void expect(const std::string& s) {
    if (!consume(s)) throw std::runtime_error("'" + s + "' expected at offset " + std::to_string(pos_));
  }
  void skip_space() { pos_ = std::min(text_.find_first_not_of(" \t\r\n", pos_), text_.size()); }

  const std::string& text_;
  std::size_t pos_ = 0;
};

// ---- XDMF elements ----------------------------------------------------------------------------------------

enum class Number { kFloat64, kInt64, kInt32 };

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// A DataItem: Format "HDF" (text "FILE:/DATASET") or "XML" (text the values), with an optional Name.
Element data_item(const std::string& dims, Number type, const std::string& format, std::string text,
                  const std::string& name = "") {
  Element e{"DataItem", {}, std::move(text), {}};
  if (!name.empty()) e.attributes.emplace_back("Name", name);
  e.attributes.insert(e.attributes.end(), {{"Dimensions", dims},
                                           {"NumberType", type == Number::kFloat64 ? "Float" : "Int"},
                                           {"Precision", type == Number::kInt32 ? "4" : "8"},
                                           {"Format", format}});
  return e;
}

Element hdf_item(const std::string& dims, Number type, const std::string& file, const std::string& dataset) {
  return data_item(dims, type, "HDF", file + ":" + (dataset.starts_with('/') ? "" : "/") + dataset);
}

/// The (file, dataset) an HDF DataItem refers to.
std::pair<std::string, std::string> hdf_reference(const Element& item) {
  const std::size_t colon = item.text.rfind(":/");
  if (colon == std::string::npos) throw std::runtime_error("bad HDF reference '" + item.text + "'");
  return {item.text.substr(0, colon), item.text.substr(colon + 1)};
}

Element topology(const std::string& type, const std::string& elements, const char* nodes, Element item) {
  return {"Topology",
          {{"TopologyType", type}, {"NumberOfElements", elements}, {"NodesPerElement", nodes}},
          "",
          {std::move(item)}};
}

Element attribute(const std::string& name, bool vector, bool cell, Element item) {
  return {
      "Attribute",
      {{"Name", name}, {"AttributeType", vector ? "Vector" : "Scalar"}, {"Center", cell ? "Cell" : "Node"}},
      "",
      {std::move(item)}};
}

/// A uniform grid at `time_s` made of `parts` (topology, geometry, attributes).
Element grid(const std::string& name, double time_s, std::vector<Element> parts) {
  parts.insert(parts.begin(), Element{"Time", {{"Value", number(time_s)}}, "", {}});
  return {"Grid", {{"Name", name}, {"GridType", "Uniform"}}, "", std::move(parts)};
}

double grid_time(const Element& grid) { return std::stod(grid.child("Time").attribute("Value")); }

Element temporal_collection(const std::string& name, std::vector<Element> grids) {
  return {"Grid",
          {{"Name", name}, {"GridType", "Collection"}, {"CollectionType", "Temporal"}},
          "",
          std::move(grids)};
}

/// Every grid of `collections` whose name starts with `prefix`, in file order.
std::vector<const Element*> grids_named(const std::vector<Element>& collections, const std::string& prefix) {
  std::vector<const Element*> grids;
  for (const Element& c : collections)
    for (const Element& g : c.children)
      if (g.tag == "Grid" && g.attribute("Name").starts_with(prefix)) grids.push_back(&g);
  return grids;
}

// ---- the index file ---------------------------------------------------------------------------------------

/// Appends `output` and rewrites `path` with render(); on failure `outputs` is left as it was.
template <class Output, class Render>
void append_and_write(std::vector<Output>& outputs, Output output, const std::string& path,
                      const Render& render) {
  outputs.push_back(std::move(output));
  try {
    fault_point("xdmf", path);
    write_file_atomically(path, render());
  } catch (...) {
    outputs.pop_back();
    throw;
  }
}

/// Hands the collections of the index `path` to `load`; nothing if there is no such file. IoError if it
/// cannot be read, or ("cannot parse ...") if it or `load` finds it is not what this code writes.
template <class Load>
void load_index(const std::string& path, const Load& load) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;  // no index yet
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw core::IoError("cannot read XDMF index '" + path + "'");
  const std::string text = buffer.str();
  try {
    load(Parser(text).collections());
  } catch (const std::exception& e) {
    throw core::IoError("cannot parse XDMF index '" + path + "': " + e.what());
  }
}

}  // namespace

// ---- fields ----------------------------------------------------------------------------------------------

XdmfSeries::XdmfSeries(std::string xmf_path, std::int64_t nx, std::int64_t ny, double h_m)
    : path_(std::move(xmf_path)), nx_(nx), ny_(ny), h_(h_m) {}

std::string XdmfSeries::render() const {
  const std::string dims = std::to_string(ny_) + " " + std::to_string(nx_);
  // A one-cell-thick 3DCoRectMesh ("1 ny nx", values in z y x order): ParaView's Xdmf3 reader puts a
  // 2DCoRectMesh in the y-z plane, this lies in the x-y plane. The attributes keep their 2D shape (ny nx),
  // the shape of the HDF5 datasets.
  const Element mesh{"Topology", {{"TopologyType", "3DCoRectMesh"}, {"Dimensions", "1 " + dims}}, "", {}};
  const std::string origin = "0 " + number(0.5 * h_) + " " + number(0.5 * h_);
  const std::string spacing = number(h_) + " " + number(h_) + " " + number(h_);
  const Element geometry{"Geometry",
                         {{"GeometryType", "ORIGIN_DXDYDZ"}},
                         "",
                         {data_item("3", Number::kFloat64, "XML", origin, "Origin"),
                          data_item("3", Number::kFloat64, "XML", spacing, "Spacing")}};
  std::vector<Element> grids;
  for (std::size_t n = 0; n < outputs_.size(); ++n) {
    std::vector<Element> parts = {mesh, geometry};
    for (const XdmfField& f : outputs_[n].fields) {
      const Number type = f.int32 ? Number::kInt32 : Number::kFloat64;
      Element item = hdf_item(f.vector ? dims + " 3" : dims, type, outputs_[n].h5_file, f.dataset);
      parts.push_back(attribute(f.name, f.vector, false, std::move(item)));
    }
    grids.push_back(grid("output_" + std::to_string(n), outputs_[n].time_s, std::move(parts)));
  }
  return xdmf_text({temporal_collection("fields", std::move(grids))});
}

void XdmfSeries::add(double time_s, const std::string& h5_file, const std::vector<XdmfField>& fields) {
  for (const XdmfField& f : fields)
    if (f.vector && f.int32)
      throw std::invalid_argument("XdmfSeries: field '" + f.name + "' is vector and int32");
  append_and_write(outputs_, Output{time_s, h5_file, fields}, path_, [this] { return render(); });
}

std::size_t XdmfSeries::load_existing(double max_time_s) {
  outputs_.clear();
  const std::string lattice = "1 " + std::to_string(ny_) + " " + std::to_string(nx_);
  load_index(path_, [&](const std::vector<Element>& collections) {
    std::vector<Output> kept;
    for (const Element* g : grids_named(collections, "output_")) {
      Output out{grid_time(*g), "", {}};
      if (g->child("Topology").attribute("Dimensions") != lattice)
        throw std::runtime_error("the lattice is not " + lattice.substr(2));
      for (const Element& a : g->children) {
        if (a.tag != "Attribute") continue;
        const Element& item = a.child("DataItem");
        const auto [file, dataset] = hdf_reference(item);
        if (out.h5_file.empty()) out.h5_file = file;
        out.fields.push_back({a.attribute("Name"), dataset, a.attribute("AttributeType") == "Vector",
                              item.attribute("NumberType") == "Int"});
      }
      if (out.time_s <= max_time_s) kept.push_back(std::move(out));
    }
    outputs_ = std::move(kept);
  });
  return outputs_.size();
}

// ---- particles -------------------------------------------------------------------------------------------

namespace {

/// Output k's grains: Polyvertex points at the particle positions, node attributes.
Element grains_grid(std::size_t k, double time_s, const std::string& file, std::size_t particles) {
  const std::string n = std::to_string(particles), n3 = n + " 3";
  auto node = [&](const char* set, bool vector, Number type) {
    return attribute(set, vector, false, hdf_item(vector ? n3 : n, type, file, set));
  };
  return grid(
      "particles_" + std::to_string(k), time_s,
      {topology("Polyvertex", n, "1", hdf_item(n, Number::kInt64, file, "point_index")),
       Element{"Geometry", {{"GeometryType", "XYZ"}}, "", {hdf_item(n3, Number::kFloat64, file, "position")}},
       node("id", false, Number::kInt64), node("velocity", true, Number::kFloat64),
       node("angular_velocity", false, Number::kFloat64), node("radius", false, Number::kFloat64),
       node("force", true, Number::kFloat64), node("external_force", true, Number::kFloat64)});
}

/// Output k's bonds: two-node Polylines between the particle positions, cell attributes.
Element bonds_grid(std::size_t k, double time_s, const std::string& file, std::size_t particles,
                   std::size_t bonds) {
  const std::string m = std::to_string(bonds), n3 = std::to_string(particles) + " 3";
  auto cell = [&](const char* set, Number type) {
    return attribute(set, false, true, hdf_item(m, type, file, set));
  };
  return grid(
      "bonds_" + std::to_string(k), time_s,
      {topology("Polyline", m, "2", hdf_item(m + " 2", Number::kInt64, file, "bond_lines")),
       Element{"Geometry", {{"GeometryType", "XYZ"}}, "", {hdf_item(n3, Number::kFloat64, file, "position")}},
       cell("bond_normal_force", Number::kFloat64), cell("bond_state", Number::kInt32)});
}

}  // namespace

std::string ParticleXdmfSeries::render() const {
  std::vector<Element> grains, bonds;
  for (std::size_t k = 0; k < outputs_.size(); ++k) {
    const Output& o = outputs_[k];
    grains.push_back(grains_grid(k, o.time_s, o.h5_file, o.particles));
    if (o.bonds > 0) bonds.push_back(bonds_grid(k, o.time_s, o.h5_file, o.particles, o.bonds));
  }
  std::vector<Element> collections;
  collections.push_back(temporal_collection("particles", std::move(grains)));
  if (!bonds.empty()) collections.push_back(temporal_collection("bonds", std::move(bonds)));
  return xdmf_text(std::move(collections));
}

void ParticleXdmfSeries::add(double time_s, const std::string& h5_file, std::size_t particles,
                             std::size_t bonds) {
  append_and_write(outputs_, Output{time_s, h5_file, particles, bonds}, path_, [this] { return render(); });
}

std::size_t ParticleXdmfSeries::load_existing(double max_time_s) {
  outputs_.clear();
  load_index(path_, [&](const std::vector<Element>& collections) {
    std::vector<Output> kept;
    for (const bool bonds : {false, true}) {
      for (const Element* g : grids_named(collections, bonds ? "bonds_" : "particles_")) {
        const Element& topo = g->child("Topology");
        const std::string file = hdf_reference(topo.child("DataItem")).first;
        const std::size_t count = std::stoull(topo.attribute("NumberOfElements"));
        if (grid_time(*g) > max_time_s) continue;
        if (!bonds) kept.push_back({grid_time(*g), file, count, 0});
        for (Output& o : kept)
          if (bonds && o.h5_file == file) o.bonds = count;
      }
    }
    outputs_ = std::move(kept);
  });
  return outputs_.size();
}

}  // namespace bplbm::io
