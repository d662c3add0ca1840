#include "mdevio/datasets/text_table.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <system_error>

#include "mdevio/datasets/dataset_error.h"

namespace mdevio::datasets {
namespace {

std::string Trim(const std::string& s) {
  // The characters std::isspace knows (the whitespace splitter uses it): a line of only
  // form feeds or vertical tabs is blank, not a row without fields.
  const char* ws = " \t\n\v\f\r";
  const std::size_t b = s.find_first_not_of(ws);
  if (b == std::string::npos) return {};
  const std::size_t e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

std::vector<std::string> Split(const std::string& line, Separator separator) {
  std::vector<std::string> out;
  if (separator == Separator::kComma) {
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      out.push_back(Trim(line.substr(start, comma - start)));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  } else {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      if (i >= line.size()) break;
      std::size_t j = i;
      while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
      out.push_back(line.substr(i, j - i));
      i = j;
    }
  }
  return out;
}

}  // namespace

TextTable ReadTextTable(const std::string& path, Separator separator) {
  std::ifstream in(path);
  if (!in) throw DatasetError(path, 0, "", "cannot open file");
  TextTable table;
  table.path = path;
  std::string raw;
  int line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = Trim(raw);
    if (line.empty()) continue;
    if (line[0] == '#') {
      table.comment_lines.push_back(line.substr(1));
      continue;
    }
    table.rows.push_back(TextRow{line_no, Split(line, separator)});
  }
  if (in.bad()) throw DatasetError(path, line_no, "", "read error");
  return table;
}

int64_t ParseInt64(const std::string& text, const std::string& file, int line,
                   const std::string& field) {
  const std::string t = Trim(text);
  if (t.empty()) throw DatasetError(file, line, field, "empty value, expected an integer");
  int64_t value = 0;
  const char* begin = t.data();
  const char* end = t.data() + t.size();
  if (*begin == '+') ++begin;  // from_chars rejects a leading '+'
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec == std::errc::result_out_of_range)
    throw DatasetError(file, line, field, "integer '" + t + "' out of the int64 range");
  if (ec != std::errc() || ptr != end)
    throw DatasetError(file, line, field, "'" + t + "' is not an integer");
  return value;
}

double ParseDouble(const std::string& text, const std::string& file, int line,
                   const std::string& field) {
  const std::string t = Trim(text);
  if (t.empty()) throw DatasetError(file, line, field, "empty value, expected a number");
  double value = 0;
  const char* begin = t.data();
  const char* end = t.data() + t.size();
  if (*begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec == std::errc::result_out_of_range)
    throw DatasetError(file, line, field, "number '" + t + "' out of the double range");
  if (ec != std::errc() || ptr != end)
    throw DatasetError(file, line, field, "'" + t + "' is not a number");
  if (!std::isfinite(value))
    throw DatasetError(file, line, field, "'" + t + "' is not a finite number");
  return value;
}

RowParser::RowParser(const TextTable& table, const TextRow& row,
                     const std::vector<std::string>& columns)
    : table_(table), row_(row), columns_(columns) {
  const std::size_t n = row.fields.size();
  // "a,b," splits into three fields, the last one empty: report it as missing, not as empty.
  std::size_t effective = n;
  while (effective > 0 && row.fields[effective - 1].empty()) --effective;
  if (effective < columns.size()) {
    throw DatasetError(table.path, row.line, columns[effective],
                       "missing column (row has " + std::to_string(effective) + " of " +
                           std::to_string(columns.size()) + " columns)");
  }
  if (n > columns.size()) {
    throw DatasetError(table.path, row.line, "",
                       "row has " + std::to_string(n) + " columns, expected " +
                           std::to_string(columns.size()));
  }
}

int64_t RowParser::Int64(std::size_t column) const {
  return ParseInt64(row_.fields.at(column), table_.path, row_.line, columns_.at(column));
}

double RowParser::Double(std::size_t column) const {
  return ParseDouble(row_.fields.at(column), table_.path, row_.line, columns_.at(column));
}

const std::string& RowParser::Text(std::size_t column) const {
  const std::string& s = row_.fields.at(column);
  if (s.empty()) throw DatasetError(table_.path, row_.line, columns_.at(column), "empty value");
  return s;
}

void CheckIncreasing(int64_t previous_t_ns, int64_t t_ns, bool has_previous,
                     const std::string& file, int line, const std::string& field) {
  if (!has_previous) return;
  if (t_ns == previous_t_ns)
    throw DatasetError(file, line, field, "duplicate timestamp " + std::to_string(t_ns));
  if (t_ns < previous_t_ns)
    throw DatasetError(file, line, field,
                       "timestamp " + std::to_string(t_ns) + " is earlier than the previous one (" +
                           std::to_string(previous_t_ns) + "); timestamps must increase");
}

}  // namespace mdevio::datasets
