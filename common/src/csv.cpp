#include "biax/common/csv.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string_view>

#include "biax/common/error.h"

namespace biax {
namespace {

std::string_view trimmed(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::vector<std::string> split_line(std::string_view line, std::size_t expected_cells) {
  std::vector<std::string> cells;
  cells.reserve(expected_cells);
  // Most lines have neither quotes nor stray carriage returns: each cell is then its trimmed
  // slice of the line, built once (a 1 M-row table read in ~2/3 of the time).
  bool plain = true;
  for (const char c : line) plain = plain && c != '"' && c != '\r';  // find_first_of: a memchr per byte
  if (plain) {
    for (std::size_t start = 0;;) {
      const std::size_t comma = line.find(',', start);
      cells.emplace_back(trimmed(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
      if (comma == std::string_view::npos) return cells;
      start = comma + 1;
    }
  }
  std::string cell;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.push_back(std::move(cell));
      cell.clear();
    } else if (c != '\r') {
      cell += c;
    }
  }
  cells.push_back(std::move(cell));
  for (auto& s : cells) {  // trim spaces around cells
    const auto b = s.find_first_not_of(" \t");
    const auto e = s.find_last_not_of(" \t");
    s = (b == std::string::npos) ? std::string() : s.substr(b, e - b + 1);
  }
  return cells;
}

}  // namespace

bool CsvTable::has_column(const std::string& name) const { return find_column(name).has_value(); }

std::optional<std::size_t> CsvTable::find_column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  return std::nullopt;
}

std::size_t CsvTable::column(const std::string& name) const {
  if (auto i = find_column(name)) return *i;
  std::string have;
  for (const auto& c : columns) have += (have.empty() ? "" : ",") + c;
  throw Error(source + ": column '" + name + "': expected in the header (found: " + have + ")");
}

double CsvTable::number(std::size_t row, std::size_t col) const {
  const std::string& cell = rows.at(row).at(col);
  double value = 0;
  const char* begin = cell.data();
  const char* end = begin + cell.size();
  auto [ptr, ec] = std::from_chars(begin, end, value);
  if (cell.empty() || ec != std::errc() || ptr != end) {
    // from_chars does not accept "nan"/"inf" spellings from every writer; try those.
    if (cell == "nan" || cell == "NaN") return std::nan("");
    throw Error(source + ":" + std::to_string(line_numbers.at(row)) + ": column '" +
                columns.at(col) + "': expected a number, got '" + cell + "'");
  }
  return value;
}

double CsvTable::number_or_missing(std::size_t row, std::size_t col) const {
  return rows.at(row).at(col).empty() ? std::nan("") : number(row, col);
}

long long CsvTable::integer(std::size_t row, std::size_t col) const {
  const double value = number(row, col);
  // inf and integers beyond long long's range (1e300) are no integers: converting them is UB.
  if (value != std::floor(value) || !(value >= -9223372036854775808.0 && value < 9223372036854775808.0))
    throw Error(source + ":" + std::to_string(line_numbers.at(row)) + ": column '" +
                columns.at(col) + "': expected an integer, got '" + rows[row][col] + "'");
  return static_cast<long long>(value);
}

std::vector<double> CsvTable::numbers(const std::string& name) const {
  const std::size_t col = column(name);
  std::vector<double> out(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) out[i] = number(i, col);
  return out;
}

CsvTable parse_csv(const std::string& text, const std::string& source) {
  CsvTable table;
  table.source = source;
  // A UTF-8 byte-order mark (spreadsheets write one) is not part of the first column's name.
  std::size_t pos = text.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0, line_number = 0;
  bool have_header = false;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.find_first_not_of(" \t") == std::string::npos || line[0] == '#') {
      if (end == text.size()) break;
      continue;
    }
    auto cells = split_line(line, table.columns.size());
    if (!have_header) {
      table.columns = std::move(cells);
      have_header = true;
      // Which of two same-named columns a reader takes is arbitrary: refuse the table instead.
      for (std::size_t i = 0; i < table.columns.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
          if (table.columns[i] == table.columns[j])
            throw Error(source + ":" + std::to_string(line_number) + ": column '" + table.columns[i] +
                        "': expected once in the header, found twice (columns " + std::to_string(j + 1) + " and " +
                        std::to_string(i + 1) + ")");
    } else {
      if (cells.size() != table.columns.size())
        throw Error(source + ":" + std::to_string(line_number) + ": expected " +
                    std::to_string(table.columns.size()) + " cells as in the header, got " +
                    std::to_string(cells.size()));
      table.rows.push_back(std::move(cells));
      table.line_numbers.push_back(line_number);
    }
    if (end == text.size()) break;
  }
  if (!have_header) throw Error(source + ": expected a CSV header line, the file is empty");
  return table;
}

CsvTable read_csv(const std::filesystem::path& path) {
  return parse_csv(read_file(path), path.string());
}

CsvWriter::CsvWriter(const std::filesystem::path& path, const std::vector<std::string>& columns,
                     int significant_digits)
    : file_(path), column_count_(columns.size()), digits_(significant_digits) {
  for (std::size_t i = 0; i < columns.size(); ++i) file_.stream() << (i ? "," : "") << columns[i];
  file_.stream() << '\n';
}

void CsvWriter::separator() {
  if (cells_in_row_ > 0) file_.stream() << ',';
  ++cells_in_row_;
}

CsvWriter& CsvWriter::operator<<(double value) {
  separator();
  if (std::isnan(value)) {
    file_.stream() << missing_text_;
  } else {
    std::snprintf(number_buffer_, sizeof number_buffer_, "%.*g", digits_, value);
    file_.stream() << number_buffer_;
  }
  return *this;
}

CsvWriter& CsvWriter::operator<<(long long value) {
  separator();
  file_.stream() << value;
  return *this;
}

CsvWriter& CsvWriter::operator<<(const std::string& value) {
  separator();
  if (value.find_first_of(",\"\n") != std::string::npos) {
    std::string quoted = "\"";
    for (char c : value) quoted += (c == '"') ? std::string("\"\"") : std::string(1, c);
    file_.stream() << quoted << '"';
  } else {
    file_.stream() << value;
  }
  return *this;
}

void CsvWriter::end_row() {
  if (cells_in_row_ != column_count_)
    throw Error(file_.path().string() + ": internal: row has " + std::to_string(cells_in_row_) +
                " cells, header has " + std::to_string(column_count_));
  file_.stream() << '\n';
  cells_in_row_ = 0;
}

void CsvWriter::commit() { file_.commit(); }

}  // namespace biax
