// analysis/src/csv_table.h — numeric tables read from telemetry CSV files and thesis-style logs.
//
// Every reader error names the file, the 1-based line and the reason ("frames.csv:7: column
// 'swap_ns': 'abc' is not a number"), so a broken log is fixed, not guessed at. The one damage
// that is tolerated is a cut-off last line (a run killed mid-write): it is dropped and a warning
// naming file and line goes into Table::warnings.
#pragma once

#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"

namespace periscope::analysis {

// Column-major numbers: values[c][r] is row r of column c; line_numbers[r] is its source line.
struct Table {
  std::filesystem::path file;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> values;
  std::vector<std::size_t> line_numbers;
  std::vector<std::string> warnings;  // "file:line: ..." for rows dropped

  std::size_t rowCount() const { return line_numbers.size(); }
  // The column called `name`, which the reader was asked for (asserted).
  std::span<const double> column(std::string_view name) const;
  bool has(std::string_view name) const;  // false for an optional column the file lacks
};

// A Periscope telemetry CSV (docs/telemetry.md): a header row of names, then comma-separated
// numbers. Only `required` columns are parsed (found by name, in any position; other columns
// are ignored, as producers may add columns). Fails on an empty file, a missing column, a row
// whose field count differs from the header's, a required cell that is not a number (or is NaN
// or infinite in an integer column: *_ns, *_index, *_count, *_flag, *_code), and a file with
// no data rows. `optional` columns are parsed the same way when the header has them.
// TelemetryWriter ends every row with a newline, so a last line without one was cut off (even
// if it parses: a number may have lost digits): it is dropped with a warning.
core::Result<Table> readTelemetryCsv(const std::filesystem::path& file,
                                     std::span<const std::string_view> required,
                                     std::span<const std::string_view> optional = {});
inline core::Result<Table> readTelemetryCsv(const std::filesystem::path& file,
                                            std::initializer_list<std::string_view> required) {
  return readTelemetryCsv(file,
                          std::span<const std::string_view>(required.begin(), required.size()));
}

// A header-less log of numbers separated by any run of spaces, tabs, '_', ';' or ','
// (the thesis's RAPID and Qt logs). Blank lines and lines starting with '#' are skipped.
// Every row must have the same field count as the first; columns are named "field1".. .
// Loggers may omit the final newline, so a last line without one is kept when it parses and
// dropped with a warning when it does not.
core::Result<Table> readDelimitedNumbers(const std::filesystem::path& file);

// Splits one CSV line at commas (no quoting: telemetry never writes quotes).
std::vector<std::string_view> splitCsvLine(std::string_view line);
// Parses a whole field as a finite or non-finite double; false if any character is left over.
bool parseNumber(std::string_view text, double& out);

}  // namespace periscope::analysis
