// Delimited text files (EuRoC csv, TartanAir pose txt) read into rows of fields, and the field
// parsers that turn text into numbers with file:line:field errors.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mdevio::datasets {

enum class Separator { kComma, kWhitespace };

struct TextRow {
  int line = 0;  // 1-based line number in the file
  std::vector<std::string> fields;  // trimmed
};

struct TextTable {
  std::string path;
  std::vector<std::string> comment_lines;  // lines starting with '#', without the '#'
  std::vector<TextRow> rows;               // non-blank, non-comment lines
};

// Reads the whole file. Lines whose first non-blank character is '#' are comments; blank lines
// are skipped; '\r' line ends (files edited on Windows) are accepted. Throws DatasetError if the
// file cannot be opened.
TextTable ReadTextTable(const std::string& path, Separator separator);

// Strict parsers: the whole (trimmed) text must be the number; non-finite values are rejected.
int64_t ParseInt64(const std::string& text, const std::string& file, int line,
                   const std::string& field);
double ParseDouble(const std::string& text, const std::string& file, int line,
                   const std::string& field);

// One row with named columns: the constructor checks the column count, the accessors parse.
class RowParser {
 public:
  // Throws DatasetError naming the first missing column (or the count of extra ones).
  RowParser(const TextTable& table, const TextRow& row, const std::vector<std::string>& columns);

  int64_t Int64(std::size_t column) const;
  double Double(std::size_t column) const;
  const std::string& Text(std::size_t column) const;

 private:
  const TextTable& table_;
  const TextRow& row_;
  const std::vector<std::string>& columns_;
};

// Timestamps must be strictly increasing: duplicates and steps back are errors in every reader.
void CheckIncreasing(int64_t previous_t_ns, int64_t t_ns, bool has_previous,
                     const std::string& file, int line, const std::string& field);

}  // namespace mdevio::datasets
