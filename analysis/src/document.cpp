// analysis/src/document.cpp — Markdown and HTML renderings of a report.
#include "analysis/document.h"

#include <algorithm>

namespace periscope::analysis {
namespace {

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

std::string markdownCell(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (c == '|')
      out += "\\|";
    else
      out += c;
  }
  return out;
}

}  // namespace

void Document::heading(int level, std::string text) {
  blocks_.emplace_back(Heading{std::clamp(level, 1, 4), std::move(text)});
}
void Document::paragraph(std::string text) {
  blocks_.emplace_back(Paragraph{std::move(text)});
}
void Document::table(std::vector<std::string> header, std::vector<std::vector<std::string>> rows) {
  blocks_.emplace_back(Table{std::move(header), std::move(rows)});
}
void Document::image(std::string relative_path, std::string caption) {
  blocks_.emplace_back(Image{std::move(relative_path), std::move(caption)});
}

std::string escapeHtml(std::string_view text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// GCC 12 at -O3 flags `"literal" + std::string temporary` (basic_string::insert inlined) with a
// false -Wrestrict: GCC bug 105329. Silenced for the two renderers, which build text that way.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrestrict"
#endif
std::string Document::markdown() const {
  std::string out;
  for (const auto& block : blocks_) {
    std::visit(Overloaded{
                   [&](const Heading& h) {
                     out += std::string(static_cast<std::size_t>(h.level), '#') + " " + h.text +
                            "\n\n";
                   },
                   [&](const Paragraph& p) { out += p.text + "\n\n"; },
                   [&](const Table& t) {
                     out += "|";
                     for (const auto& h : t.header) out += " " + markdownCell(h) + " |";
                     out += "\n|";
                     for (std::size_t i = 0; i < t.header.size(); ++i) out += "---|";
                     out += "\n";
                     for (const auto& row : t.rows) {
                       out += "|";
                       for (const auto& c : row) out += " " + markdownCell(c) + " |";
                       out += "\n";
                     }
                     out += "\n";
                   },
                   [&](const Image& i) { out += "![" + i.caption + "](" + i.path + ")\n\n"; },
               },
               block);
  }
  return out;
}

std::string Document::html(std::string_view title) const {
  std::string out =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
      escapeHtml(title) +
      "</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:auto}"
      "table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px;"
      "text-align:right}img{max-width:100%}</style>\n</head>\n<body>\n";
  for (const auto& block : blocks_) {
    std::visit(Overloaded{
                   [&](const Heading& h) {
                     const std::string tag = "h" + std::to_string(h.level);
                     out += "<" + tag + ">" + escapeHtml(h.text) + "</" + tag + ">\n";
                   },
                   [&](const Paragraph& p) { out += "<p>" + escapeHtml(p.text) + "</p>\n"; },
                   [&](const Table& t) {
                     out += "<table>\n<tr>";
                     for (const auto& h : t.header) out += "<th>" + escapeHtml(h) + "</th>";
                     out += "</tr>\n";
                     for (const auto& row : t.rows) {
                       out += "<tr>";
                       for (const auto& c : row) out += "<td>" + escapeHtml(c) + "</td>";
                       out += "</tr>\n";
                     }
                     out += "</table>\n";
                   },
                   [&](const Image& i) {
                     out += "<figure><img src=\"" + escapeHtml(i.path) + "\" alt=\"" +
                            escapeHtml(i.caption) + "\"><figcaption>" + escapeHtml(i.caption) +
                            "</figcaption></figure>\n";
                   },
               },
               block);
  }
  out += "</body>\n</html>\n";
  return out;
}
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic pop
#endif

}  // namespace periscope::analysis
