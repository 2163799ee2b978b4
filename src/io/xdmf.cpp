// XDMF 3 temporal collection of 2DCoRectMesh grids, rewritten atomically after every output.
#include "bplbm/io/xdmf.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "bplbm/core/error.hpp"
#include "bplbm/io/summary.hpp"

namespace bplbm::io {
namespace {

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string unescape(const std::string& s) {
  static const std::pair<const char*, char> kEntities[] = {
      {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    bool matched = false;
    if (s[i] == '&')
      for (const auto& [entity, c] : kEntities)
        if (s.compare(i, std::char_traits<char>::length(entity), entity) == 0) {
          out += c;
          i += std::char_traits<char>::length(entity);
          matched = true;
          break;
        }
    if (!matched) out += s[i++];
  }
  return out;
}

/// Value of attribute `name="..."` in `tag`; throws std::runtime_error if missing.
std::string xml_attribute(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const std::size_t start = tag.find(key);
  if (start == std::string::npos) throw std::runtime_error("missing " + name);
  const std::size_t begin = start + key.size();
  const std::size_t end = tag.find('"', begin);
  if (end == std::string::npos) throw std::runtime_error("unterminated " + name);
  return unescape(tag.substr(begin, end - begin));
}

}  // namespace

XdmfSeries::XdmfSeries(std::string xmf_path, std::int64_t nx, std::int64_t ny, double h_m)
    : path_(std::move(xmf_path)), nx_(nx), ny_(ny), h_(h_m) {}

std::string XdmfSeries::render() const {
  const std::string dims = std::to_string(ny_) + " " + std::to_string(nx_);
  // A one-cell-thick 3DCoRectMesh ("1 ny nx", values in z y x order): ParaView's Xdmf3 reader puts a
  // 2DCoRectMesh in the y-z plane, this lies in the x-y plane. The attributes keep their 2D shape (ny nx),
  // the shape of the HDF5 datasets.
  const std::string topology_dims = "1 " + dims;
  const std::string origin = "0 " + number(0.5 * h_) + " " + number(0.5 * h_);
  const std::string spacing = number(h_) + " " + number(h_) + " " + number(h_);
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    << "<Xdmf xmlns:xi=\"http://www.w3.org/2001/XInclude\" Version=\"3.0\">\n"
    << "  <Domain>\n"
    << "    <Grid Name=\"fields\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t n = 0; n < outputs_.size(); ++n) {
    const Output& out = outputs_[n];
    x << "      <Grid Name=\"output_" << n << "\" GridType=\"Uniform\">\n"
      << "        <Time Value=\"" << number(out.time_s) << "\"/>\n"
      << "        <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << topology_dims << "\"/>\n"
      << "        <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
      << "          <DataItem Name=\"Origin\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" "
         "Format=\"XML\">"
      << origin << "</DataItem>\n"
      << "          <DataItem Name=\"Spacing\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" "
         "Format=\"XML\">"
      << spacing << "</DataItem>\n"
      << "        </Geometry>\n";
    for (const XdmfField& f : out.fields) {
      const std::string dataset = f.dataset.starts_with('/') ? f.dataset : "/" + f.dataset;
      const char* type =
          f.int32 ? "NumberType=\"Int\" Precision=\"4\"" : "NumberType=\"Float\" Precision=\"8\"";
      x << "        <Attribute Name=\"" << escape(f.name) << "\" AttributeType=\""
        << (f.vector ? "Vector" : "Scalar") << "\" Center=\"Node\">\n"
        << "          <DataItem Dimensions=\"" << dims << (f.vector ? " 3" : "") << "\" " << type
        << " Format=\"HDF\">" << escape(out.h5_file + ":" + dataset) << "</DataItem>\n"
        << "        </Attribute>\n";
    }
    x << "      </Grid>\n";
  }
  x << "    </Grid>\n"
    << "  </Domain>\n"
    << "</Xdmf>\n";
  return x.str();
}

void XdmfSeries::add(double time_s, const std::string& h5_file, const std::vector<XdmfField>& fields) {
  for (const XdmfField& f : fields)
    if (f.vector && f.int32)
      throw std::invalid_argument("XdmfSeries: field '" + f.name + "' is vector and int32");
  outputs_.push_back({time_s, h5_file, fields});
  try {
    write_file_atomically(path_, render());
  } catch (...) {
    outputs_.pop_back();
    throw;
  }
}

std::size_t XdmfSeries::load_existing(double max_time_s) {
  outputs_.clear();
  std::ifstream in(path_, std::ios::binary);
  if (!in) return 0;  // no index yet
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw core::IoError("cannot read XDMF index '" + path_ + "'");
  const std::string text = buffer.str();
  const std::string dims = std::to_string(ny_) + " " + std::to_string(nx_);
  try {
    std::size_t pos = 0;
    while ((pos = text.find("<Grid Name=\"output_", pos)) != std::string::npos) {
      const std::size_t grid_end = text.find("</Grid>", pos);
      if (grid_end == std::string::npos) throw std::runtime_error("unterminated Grid");
      const std::string grid = text.substr(pos, grid_end - pos);
      pos = grid_end;
      Output out{};
      const std::size_t time_tag = grid.find("<Time ");
      if (time_tag == std::string::npos) throw std::runtime_error("Grid without Time");
      out.time_s =
          std::stod(xml_attribute(grid.substr(time_tag, grid.find('>', time_tag) - time_tag), "Value"));
      const std::size_t topo = grid.find("<Topology ");
      if (topo == std::string::npos ||
          xml_attribute(grid.substr(topo, grid.find('>', topo) - topo), "Dimensions") != "1 " + dims)
        throw std::runtime_error("the lattice is not " + dims);
      std::size_t a = 0;
      while ((a = grid.find("<Attribute ", a)) != std::string::npos) {
        const std::string tag = grid.substr(a, grid.find('>', a) - a);
        const std::size_t item = grid.find("<DataItem ", a);
        const std::size_t item_open = grid.find('>', item);
        const std::size_t item_close = grid.find("</DataItem>", item_open);
        if (item == std::string::npos || item_open == std::string::npos || item_close == std::string::npos)
          throw std::runtime_error("Attribute without DataItem");
        const std::string item_tag = grid.substr(item, item_open - item);
        const std::string ref = unescape(grid.substr(item_open + 1, item_close - item_open - 1));
        const std::size_t colon = ref.rfind(":/");
        if (colon == std::string::npos) throw std::runtime_error("bad HDF reference '" + ref + "'");
        if (out.h5_file.empty()) out.h5_file = ref.substr(0, colon);
        out.fields.push_back({xml_attribute(tag, "Name"), ref.substr(colon + 1),
                              xml_attribute(tag, "AttributeType") == "Vector",
                              xml_attribute(item_tag, "NumberType") == "Int"});
        a = item_close;
      }
      if (out.time_s <= max_time_s) outputs_.push_back(std::move(out));
    }
  } catch (const std::exception& e) {
    outputs_.clear();
    throw core::IoError("cannot parse XDMF index '" + path_ + "': " + e.what());
  }
  return outputs_.size();
}

}  // namespace bplbm::io
