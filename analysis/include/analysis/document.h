// analysis/document.h — one report written both as Markdown and as HTML from the same blocks.
#pragma once

#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace periscope::analysis {

class Document {
 public:
  void heading(int level, std::string text);  // level 1..4
  void paragraph(std::string text);
  void table(std::vector<std::string> header, std::vector<std::vector<std::string>> rows);
  void image(std::string relative_path, std::string caption);

  std::string markdown() const;
  std::string html(std::string_view title) const;  // a standalone page, no scripts

 private:
  struct Heading {
    int level;
    std::string text;
  };
  struct Paragraph {
    std::string text;
  };
  struct Table {
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
  };
  struct Image {
    std::string path;
    std::string caption;
  };
  std::vector<std::variant<Heading, Paragraph, Table, Image>> blocks_;
};

std::string escapeHtml(std::string_view text);

}  // namespace periscope::analysis
