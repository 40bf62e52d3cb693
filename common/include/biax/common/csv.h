#pragma once
// CSV tables with a header line, the format every biax stage reads and writes (pandas- and
// MATLAB-readable). The reader keeps cells as text and converts on access, so an error can name
// the file, the line and the column; the writer goes through AtomicFile.
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "biax/common/atomic_file.h"

namespace biax {

struct CsvTable {
  std::string source;                          // file name, for error messages
  std::vector<std::string> columns;            // header
  std::vector<std::vector<std::string>> rows;  // rows[i][j]: cell of column j
  std::vector<std::size_t> line_numbers;       // 1-based file line of each row

  std::size_t size() const { return rows.size(); }
  bool has_column(const std::string& name) const;
  // Index of a column, or biax::Error "<file>: column '<name>': expected in the header (...)".
  std::size_t column(const std::string& name) const;
  std::optional<std::size_t> find_column(const std::string& name) const;
  // Cell as a number; throws naming file, line and column if it is not one.
  double number(std::size_t row, std::size_t column) const;
  // The same, but an empty cell (a value not measured, as rotation.csv writes it) is NaN.
  double number_or_missing(std::size_t row, std::size_t column) const;
  long long integer(std::size_t row, std::size_t column) const;
  // A whole column as numbers.
  std::vector<double> numbers(const std::string& name) const;
};

// Parses CSV text (comma separated, optional double quotes, '#' comment lines skipped).
CsvTable parse_csv(const std::string& text, const std::string& source);
CsvTable read_csv(const std::filesystem::path& path);

// Streams a table to an atomic file: header first, then rows; commit() publishes it.
class CsvWriter {
 public:
  CsvWriter(const std::filesystem::path& path, const std::vector<std::string>& columns,
            int significant_digits = 10);
  // Appends one cell to the current row.
  CsvWriter& operator<<(double value);
  CsvWriter& operator<<(long long value);
  CsvWriter& operator<<(int value) { return *this << static_cast<long long>(value); }
  CsvWriter& operator<<(std::size_t value) { return *this << static_cast<long long>(value); }
  CsvWriter& operator<<(const std::string& value);
  CsvWriter& operator<<(const char* value) { return *this << std::string(value); }
  // How a NaN cell is written: "nan" by default; "" for tables whose readers take an empty cell
  // as "not measured" (rotation.csv: r_m of a frame with no tracked sticker).
  void set_missing_text(std::string text) { missing_text_ = std::move(text); }
  // Ends the row; throws if it has the wrong number of cells.
  void end_row();
  void commit();

 private:
  void separator();
  AtomicFile file_;
  std::size_t column_count_;
  std::size_t cells_in_row_ = 0;
  int digits_;
  std::string missing_text_ = "nan";
  char number_buffer_[64];
};

}  // namespace biax
