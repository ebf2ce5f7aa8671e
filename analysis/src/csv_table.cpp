// analysis/src/csv_table.cpp — the telemetry CSV and delimited-log readers.
#include "analysis/src/csv_table.h"

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <fstream>

namespace periscope::analysis {
namespace {

core::Error errorAt(const std::filesystem::path& file, std::size_t line, const std::string& why) {
  return core::Error{file.string() + ":" + std::to_string(line) + ": " + why};
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

// Time stamps, indices, counts and flags are integers on disk: NaN or infinity there is damage.
bool mustBeFinite(std::string_view column) {
  for (std::string_view suffix : {"_ns", "_index", "_count", "_flag", "_code"})
    if (column.size() >= suffix.size() && column.substr(column.size() - suffix.size()) == suffix)
      return true;
  return false;
}

core::Result<std::ifstream> openForReading(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return core::Error{file.string() + ": cannot open for reading"};
  return in;
}

}  // namespace

std::span<const double> Table::column(std::string_view name) const {
  for (std::size_t c = 0; c < columns.size(); ++c)
    if (columns[c] == name) return values[c];
  assert(false && "Table::column: the column was not requested from the reader");
  return {};
}

bool Table::has(std::string_view name) const {
  return std::find(columns.begin(), columns.end(), name) != columns.end();
}

std::vector<std::string_view> splitCsvLine(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

bool parseNumber(std::string_view text, double& out) {
  text = trim(text);
  if (text.empty()) return false;
  if (text.front() == '+') text.remove_prefix(1);
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end;
}

core::Result<Table> readTelemetryCsv(const std::filesystem::path& file,
                                     std::span<const std::string_view> required,
                                     std::span<const std::string_view> optional) {
  auto opened = openForReading(file);
  if (!opened) return opened.error();
  std::ifstream& in = *opened;

  std::string line;
  std::size_t line_no = 1;
  if (!std::getline(in, line) || trim(line).empty())
    return errorAt(file, 1, "empty file: expected a header row of column names");
  const auto header_fields = splitCsvLine(line);
  const std::vector<std::string> header(header_fields.begin(), header_fields.end());

  Table t;
  t.file = file;
  std::vector<std::size_t> positions;
  std::string missing;
  auto find = [&](std::string_view name) { return std::find(header.begin(), header.end(), name); };
  for (std::string_view name : required) {
    const auto it = find(name);
    if (it == header.end()) {
      missing += (missing.empty() ? "'" : ", '") + std::string(name) + "'";
      continue;
    }
    positions.push_back(static_cast<std::size_t>(it - header.begin()));
    t.columns.emplace_back(name);
  }
  if (!missing.empty()) return errorAt(file, 1, "missing column " + missing + " in the header");
  for (std::string_view name : optional) {
    const auto it = find(name);
    if (it == header.end() || t.has(name)) continue;
    positions.push_back(static_cast<std::size_t>(it - header.begin()));
    t.columns.emplace_back(name);
  }
  t.values.resize(t.columns.size());

  std::vector<double> row(positions.size());
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    if (in.eof()) {  // no newline after it: cut off while being written
      t.warnings.push_back(file.string() + ":" + std::to_string(line_no) +
                           ": the last line is incomplete (no line end: the run was cut off?); "
                           "row dropped");
      break;
    }
    const auto fields = splitCsvLine(line);
    if (fields.size() != header.size())
      return errorAt(file, line_no,
                     std::to_string(fields.size()) + " fields, the header has " +
                         std::to_string(header.size()));
    for (std::size_t c = 0; c < positions.size(); ++c) {
      double v = 0.0;
      if (!parseNumber(fields[positions[c]], v))
        return errorAt(file, line_no,
                       "column '" + t.columns[c] + "': '" + std::string(fields[positions[c]]) +
                           "' is not a number");
      if (!std::isfinite(v) && mustBeFinite(t.columns[c]))
        return errorAt(file, line_no,
                       "column '" + t.columns[c] + "': '" + std::string(fields[positions[c]]) +
                           "' is not a finite number");
      row[c] = v;
    }
    for (std::size_t c = 0; c < positions.size(); ++c) t.values[c].push_back(row[c]);
    t.line_numbers.push_back(line_no);
  }
  if (t.rowCount() == 0) return errorAt(file, line_no + 1, "no data rows after the header");
  return t;
}

core::Result<Table> readDelimitedNumbers(const std::filesystem::path& file) {
  auto opened = openForReading(file);
  if (!opened) return opened.error();
  std::ifstream& in = *opened;

  Table t;
  t.file = file;
  std::string line;
  std::size_t line_no = 0;
  constexpr std::string_view kSeparators = " \t_;,\r";
  while (std::getline(in, line)) {
    ++line_no;
    const bool last_unterminated = in.eof();
    const std::string_view text = trim(line);
    if (text.empty() || text.front() == '#') continue;
    std::vector<std::string_view> fields;
    std::size_t pos = 0;
    while (pos < text.size()) {
      const std::size_t start = text.find_first_not_of(kSeparators, pos);
      if (start == std::string_view::npos) break;
      const std::size_t end = std::min(text.find_first_of(kSeparators, start), text.size());
      fields.push_back(text.substr(start, end - start));
      pos = end;
    }
    std::string problem;
    if (!t.columns.empty() && fields.size() != t.columns.size())
      problem = std::to_string(fields.size()) + " fields, the first row has " +
                std::to_string(t.columns.size());
    std::vector<double> row(fields.size());
    for (std::size_t c = 0; problem.empty() && c < fields.size(); ++c)
      if (!parseNumber(fields[c], row[c]))
        problem =
            "field " + std::to_string(c + 1) + ": '" + std::string(fields[c]) + "' is not a number";
    if (!problem.empty()) {
      if (last_unterminated && t.rowCount() > 0) {
        t.warnings.push_back(file.string() + ":" + std::to_string(line_no) +
                             ": the last line is incomplete (" + problem + "); row dropped");
        break;
      }
      return errorAt(file, line_no, problem);
    }
    if (t.columns.empty()) {
      for (std::size_t c = 0; c < fields.size(); ++c)
        t.columns.push_back("field" + std::to_string(c + 1));
      t.values.resize(fields.size());
    }
    for (std::size_t c = 0; c < fields.size(); ++c) t.values[c].push_back(row[c]);
    t.line_numbers.push_back(line_no);
  }
  if (t.rowCount() == 0) return errorAt(file, line_no + 1, "empty file: no data rows");
  return t;
}

}  // namespace periscope::analysis
