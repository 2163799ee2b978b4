// series.csv writer: header, then rows flushed one by one.
#include "bplbm/io/series.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "bplbm/core/error.hpp"
#include "bplbm/io/root_write.hpp"
#include "bplbm/io/summary.hpp"

namespace bplbm::io {
namespace {

std::string errno_text() { return std::strerror(errno); }

/// A column name, quoted as RFC 4180 asks if it holds a comma, a quote or a line break.
std::string csv_name(const std::string& name) {
  if (name.find_first_of(",\"\r\n") == std::string::npos) return name;
  std::string out = "\"";
  for (const char c : name) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string header_line(const std::vector<std::string>& columns) {
  std::string line;
  for (std::size_t k = 0; k < columns.size(); ++k) {
    if (k) line += ",";
    line += csv_name(columns[k]);
  }
  return line + "\n";
}

std::string csv_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

SeriesCsv::~SeriesCsv() {
  if (file_ != nullptr) std::fclose(file_);
}

SeriesCsv::SeriesCsv(SeriesCsv&& other) noexcept
    : path_(std::move(other.path_)), ncolumns_(other.ncolumns_), file_(std::exchange(other.file_, nullptr)) {}

SeriesCsv& SeriesCsv::operator=(SeriesCsv&& other) noexcept {
  if (this != &other) {
    if (file_ != nullptr) std::fclose(file_);
    path_ = std::move(other.path_);
    ncolumns_ = other.ncolumns_;
    file_ = std::exchange(other.file_, nullptr);
  }
  return *this;
}

void SeriesCsv::open(const std::string& path, const std::vector<std::string>& columns) {
  if (file_ != nullptr) close();
  fault_point("series", path);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw core::IoError("cannot create series '" + path + "': " + errno_text());
  const std::string header = header_line(columns);
  if (std::fwrite(header.data(), 1, header.size(), f) != header.size() || std::fflush(f) != 0) {
    const std::string why = errno_text();
    std::fclose(f);
    throw core::IoError("cannot write header of series '" + path + "': " + why);
  }
  path_ = path;
  ncolumns_ = columns.size();
  file_ = f;
}

void SeriesCsv::open_append(const std::string& path, const std::vector<std::string>& columns,
                            std::optional<double> keep_rows_up_to) {
  if (file_ != nullptr) close();
  fault_point("series", path);
  std::string text;
  {
    std::ifstream in(path, std::ios::binary);
    if (in) {
      std::ostringstream buffer;
      buffer << in.rdbuf();
      if (in.bad()) throw core::IoError("cannot read series '" + path + "'");
      text = buffer.str();
    }
  }
  if (text.empty()) return open(path, columns);
  const std::string header = header_line(columns);
  if (text.compare(0, header.size(), header) != 0)
    throw core::InputError("series '" + path + "' has other columns than this run writes (" +
                           header.substr(0, header.size() - 1) +
                           "): a continued run must keep the [analysis] of the run it continues; start it in "
                           "another output.dir instead");
  // Keep complete rows only, and with keep_rows_up_to only those whose first value is not greater.
  std::string kept = header;
  for (std::size_t pos = header.size(); pos < text.size();) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) break;  // partial last line
    const std::string line = text.substr(pos, end - pos + 1);
    pos = end + 1;
    if (keep_rows_up_to && std::strtod(line.c_str(), nullptr) > *keep_rows_up_to) continue;
    kept += line;
  }
  if (kept.size() != text.size()) write_file_atomically(path, kept);
  std::FILE* f = std::fopen(path.c_str(), "ab");
  if (f == nullptr) throw core::IoError("cannot open series '" + path + "' for appending: " + errno_text());
  path_ = path;
  ncolumns_ = columns.size();
  file_ = f;
}

void SeriesCsv::row(const std::vector<double>& values) {
  if (file_ == nullptr) throw std::logic_error("SeriesCsv::row: series is not open");
  if (values.size() != ncolumns_)
    throw std::logic_error("SeriesCsv::row: " + std::to_string(values.size()) + " values for " +
                           std::to_string(ncolumns_) + " columns of '" + path_ + "'");
  fault_point("series", path_);
  std::string line;
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (k) line += ",";
    line += csv_number(values[k]);
  }
  line += "\n";
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0)
    throw core::IoError("cannot write a row of series '" + path_ + "': " + errno_text());
}

void SeriesCsv::close() {
  if (file_ == nullptr) return;
  if (std::fclose(std::exchange(file_, nullptr)) != 0)
    throw core::IoError("cannot close series '" + path_ + "': " + errno_text());
}

}  // namespace bplbm::io
