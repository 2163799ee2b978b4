// summary.json writer and the atomic text-file write shared by the serial writers.
#include "bplbm/io/summary.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "bplbm/core/error.hpp"
#include "bplbm/core/text.hpp"
#include "bplbm/io/root_write.hpp"

namespace bplbm::io {
namespace {

std::string errno_text() { return std::strerror(errno); }

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr)
    throw core::IoError("cannot write '" + path + "': cannot open '" + tmp + "': " + errno_text());
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int write_errno = errno;
  if (std::fclose(f) != 0 || !written) {
    if (!written) errno = write_errno;
    const std::string why = errno_text();
    std::remove(tmp.c_str());
    throw core::IoError("cannot write '" + path + "': cannot write '" + tmp + "': " + why);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = errno_text();
    std::remove(tmp.c_str());
    throw core::IoError("cannot rename '" + tmp + "' to '" + path + "': " + why);
  }
}

void Summary::put(const std::string& key, Value value) {
  for (auto& [k, v] : entries_)
    if (k == key) {
      v = std::move(value);
      return;
    }
  entries_.emplace_back(key, std::move(value));
}

void Summary::set(const std::string& key, double value) { put(key, value); }
void Summary::set(const std::string& key, std::int64_t value) { put(key, value); }
void Summary::set(const std::string& key, const std::string& value) { put(key, value); }
void Summary::set(const std::string& key, bool value) { put(key, value); }

bool Summary::has(const std::string& key) const {
  for (const auto& entry : entries_)
    if (entry.first == key) return true;
  return false;
}

std::string Summary::to_json() const {
  std::string out = "{";
  bool first = true;
  for (const auto& [key, value] : entries_) {
    out += first ? "\n  " : ",\n  ";
    first = false;
    out += core::quote(key, core::TextSyntax::kJson) + ": ";
    if (const auto* d = std::get_if<double>(&value)) {
      out += json_number(*d);
    } else if (const auto* i = std::get_if<std::int64_t>(&value)) {
      out += std::to_string(*i);
    } else if (const auto* s = std::get_if<std::string>(&value)) {
      out += core::quote(*s, core::TextSyntax::kJson);
    } else {
      out += std::get<bool>(value) ? "true" : "false";
    }
  }
  return out + (first ? "}\n" : "\n}\n");
}

void Summary::write(const std::string& path) const {
  fault_point("summary", path);
  write_file_atomically(path, to_json());
}

}  // namespace bplbm::io
