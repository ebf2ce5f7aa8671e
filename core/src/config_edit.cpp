// core/src/config_edit.cpp — line-level edits of a TOML file that keep its comments and layout.
#include "core/config_edit.h"

#include <fcntl.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>

namespace periscope::core {
namespace {

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(b, e - b + 1));
}

// Lines with their line endings, so joining them gives the text back exactly.
std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    const auto nl = text.find('\n', start);
    const std::size_t end = nl == std::string::npos ? text.size() : nl + 1;
    lines.push_back(text.substr(start, end - start));
    start = end;
  }
  return lines;
}

std::string joinLines(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l;
  return s;
}

// "[name]" (with an optional trailing comment) -> "name"; nullopt for other lines. An array of
// tables ("[[name]]") is a header too, named "[name]" so it never matches a plain table.
std::optional<std::string> headerName(const std::string& line) {
  const std::string t = trim(line);
  if (t.empty() || t[0] != '[') return std::nullopt;
  if (t.rfind("[[", 0) == 0) {
    // Appended rather than "[" + ...: GCC 12 at -O3 warns -Wrestrict on that (GCC bug 105329).
    std::string name = "[";
    name += trim(t.substr(2, t.find("]]") - 2));
    name += ']';
    return name;
  }
  const auto close = t.find(']');
  if (close == std::string::npos) return std::nullopt;
  return trim(t.substr(1, close - 1));
}

// Where a key's value starts on `line`, if the line assigns `key` (bare key only).
std::optional<std::size_t> valueStart(const std::string& line, const std::string& key) {
  std::size_t i = line.find_first_not_of(" \t");
  if (i == std::string::npos || line.compare(i, key.size(), key) != 0) return std::nullopt;
  i += key.size();
  i = line.find_first_not_of(" \t", i);
  if (i == std::string::npos || line[i] != '=') return std::nullopt;
  i = line.find_first_not_of(" \t", i + 1);
  return i == std::string::npos ? line.size() : i;
}

bool isKeyValueLine(const std::string& line) {
  const std::string t = trim(line);
  return !t.empty() && t[0] != '#' && t[0] != '[' && t.find('=') != std::string::npos;
}

// The end of the value that starts at (line, col): the line and the column just past it. Knows
// quoted strings and (possibly multi-line) arrays; a comment or the line end closes a scalar.
std::pair<std::size_t, std::size_t> valueEnd(const std::vector<std::string>& lines,
                                             std::size_t line, std::size_t col) {
  int depth = 0;
  char quote = 0;
  std::size_t last_line = line, last_col = col;  // just past the last non-blank value char
  for (std::size_t l = line; l < lines.size(); ++l) {
    const std::string& s = lines[l];
    for (std::size_t c = (l == line ? col : 0); c < s.size(); ++c) {
      const char ch = s[c];
      if (quote) {
        if (ch == '\\' && quote == '"') {
          ++c;
        } else if (ch == quote) {
          quote = 0;
        }
        last_line = l, last_col = c + 1;
        continue;
      }
      if (ch == '#' || ch == '\n' || ch == '\r') break;  // a comment or the line's end
      if (ch == '"' || ch == '\'') quote = ch;
      if (ch == '[') ++depth;
      if (ch == ']') --depth;
      if (ch != ' ' && ch != '\t') last_line = l, last_col = c + 1;
      if (depth == 0 && ch == ']') return {last_line, last_col};
    }
    if (depth == 0 && !quote) break;  // a scalar ends with its line
  }
  return {last_line, last_col};
}

std::string formatted(const toml::node& n) {
  std::ostringstream out;
  n.visit([&out](const auto& v) { out << v; });
  return out.str();
}

Result<toml::table> parseText(const std::string& text, const std::string& what) {
  try {
    return toml::parse(text);
  } catch (const toml::parse_error& e) {
    return Error{what + ": " + std::string(e.description())};
  }
}

}  // namespace

std::string tomlDouble(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // "1" would read as an integer
  return s;
}

Result<std::string> editTomlText(const std::string& original,
                                 const std::vector<TomlValueEdit>& edits) {
  std::string text = original;
  for (const TomlValueEdit& e : edits) {
    auto doc = parseText(text, "not valid TOML");
    if (!doc) return doc.error();
    auto wanted = parseText("v = " + e.value_toml, e.table + "." + e.key + " = " + e.value_toml);
    if (!wanted) return wanted.error();
    const toml::node& new_value = *wanted->get("v");
    const toml::node* table_node = doc->get(e.table);
    if (table_node && !table_node->is_table()) return Error{"'" + e.table + "' is not a table"};
    if (table_node) {
      if (const toml::node* old = table_node->as_table()->get(e.key);
          old && formatted(*old) == formatted(new_value))
        continue;  // unchanged: leave the line exactly as it is
    }

    std::vector<std::string> lines = splitLines(text);
    std::optional<std::size_t> header, region_end;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const auto name = headerName(lines[i]);
      if (!name) continue;
      if (header && !region_end) region_end = i;
      if (!header && *name == e.table) header = i;
    }
    if (header && !region_end) region_end = lines.size();

    if (!header) {
      if (table_node)
        return Error{"[" + e.table + "] is not written as a plain [" + e.table +
                     "] table (dotted keys or an inline table): edit it by hand"};
      if (!text.empty() && text.back() != '\n') text += '\n';
      text += (text.empty() ? "[" : "\n[") + e.table + "]\n" + e.key + " = " + e.value_toml + "\n";
      continue;
    }

    std::optional<std::size_t> at;
    std::size_t last_key_line = *header;
    for (std::size_t i = *header + 1; i < *region_end; ++i) {
      if (valueStart(lines[i], e.key)) {
        at = i;
        break;
      }
      if (isKeyValueLine(lines[i])) last_key_line = i;
    }
    if (!at) {
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(last_key_line + 1),
                   e.key + " = " + e.value_toml + "\n");
      if (lines[last_key_line].empty() || lines[last_key_line].back() != '\n')
        lines[last_key_line] += '\n';
      text = joinLines(lines);
      continue;
    }
    const std::size_t col = *valueStart(lines[*at], e.key);
    const auto [end_line, end_col] = valueEnd(lines, *at, col);
    const std::string rest = lines[end_line].substr(end_col);  // spaces, comment, line end
    lines[*at] = lines[*at].substr(0, col) + e.value_toml + rest;
    lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(*at + 1),
                lines.begin() + static_cast<std::ptrdiff_t>(end_line + 1));
    text = joinLines(lines);
  }

  // The edit must read back as asked, or nothing is written.
  auto doc = parseText(text, "the edited file would not be valid TOML");
  if (!doc) return doc.error();
  for (const TomlValueEdit& e : edits) {
    auto wanted = parseText("v = " + e.value_toml, e.value_toml);
    if (!wanted) return wanted.error();
    const toml::node* got = doc->at_path(e.table + "." + e.key).node();
    if (!got || formatted(*got) != formatted(*wanted->get("v")))
      return Error{"editing " + e.table + "." + e.key + " in place failed: edit it by hand"};
  }
  return text;
}

Status editTomlFile(const std::filesystem::path& file, const std::vector<TomlValueEdit>& edits) {
  std::error_code ec;
  // Through a symlink, edit the file it points at (rename would replace the link).
  std::filesystem::path target = std::filesystem::weakly_canonical(file, ec);
  if (ec) target = file;
  std::string original;
  if (std::filesystem::exists(target)) {
    std::ifstream in(target, std::ios::binary);
    if (!in) return Error{"cannot read " + file.string()};
    std::ostringstream ss;
    ss << in.rdbuf();
    original = ss.str();
  }
  auto edited = editTomlText(original, edits);
  if (!edited) return Error{file.string() + ": " + edited.error().message};
  if (*edited == original && !original.empty()) return {};

  // Appended rather than "." + ...: GCC 12 at -O3 warns -Wrestrict on that (GCC bug 105329).
  std::string tmp_name = ".";
  tmp_name += target.filename().string();
  tmp_name += ".tmp";
  tmp_name += std::to_string(::getpid());
  const std::filesystem::path tmp = target.parent_path() / tmp_name;
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Error{"cannot write " + tmp.string() + ": " + std::strerror(errno)};
  const char* p = edited->data();
  std::size_t left = edited->size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      std::filesystem::remove(tmp, ec);
      return Error{"writing " + tmp.string() + " failed: " + why + " (" + file.string() +
                   " is unchanged)"};
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    std::filesystem::remove(tmp, ec);
    return Error{"writing " + tmp.string() + " failed: " + why + " (" + file.string() +
                 " is unchanged)"};
  }
  if (std::filesystem::exists(target, ec)) {
    std::filesystem::permissions(tmp, std::filesystem::status(target, ec).permissions(), ec);
  }
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::filesystem::remove(tmp, ec);
    return Error{"cannot replace " + file.string() + ": " + why};
  }
  return {};
}

}  // namespace periscope::core
