// series.csv writer (rank 0 only).
#pragma once

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace bplbm::io {

/// series.csv: a header line of column names, then one line per row, values printed with "%.17g" (NaN and
/// infinities as nan, inf, -inf). Every row is flushed, so a crashed run keeps its series. Movable, not
/// copyable; the destructor closes the file.
class SeriesCsv {
 public:
  SeriesCsv() = default;
  ~SeriesCsv();
  SeriesCsv(SeriesCsv&& other) noexcept;
  SeriesCsv& operator=(SeriesCsv&& other) noexcept;
  SeriesCsv(const SeriesCsv&) = delete;
  SeriesCsv& operator=(const SeriesCsv&) = delete;

  /// Truncates `path` and writes the header. IoError on failure.
  void open(const std::string& path, const std::vector<std::string>& columns);
  /// Restart: keeps the existing rows and appends. core::InputError (exit 2) if the header differs from
  /// `columns` (a continued run with another analysis), IoError if the file cannot be read. A missing or
  /// empty file is opened as by open(). A partial last line (a crash in mid-write) is dropped, and with
  /// `keep_rows_up_to`, so is every row whose first value is greater (rows a crashed run wrote after the
  /// checkpoint it restarts from); the file is then rewritten atomically first.
  void open_append(const std::string& path, const std::vector<std::string>& columns,
                   std::optional<double> keep_rows_up_to = std::nullopt);
  bool is_open() const { return file_ != nullptr; }
  /// Appends one row and flushes. std::logic_error if not open or values.size() != number of columns;
  /// IoError if the write fails.
  void row(const std::vector<double>& values);
  void close();  // IoError if the final close fails
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::size_t ncolumns_ = 0;
  std::FILE* file_ = nullptr;
};

}  // namespace bplbm::io
