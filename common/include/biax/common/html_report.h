#pragma once
// A self-contained HTML report: headings, paragraphs, tables and figures, the figures inlined as
// the SVG that gnuplot rendered (their .dat and .gp stay beside the report). A small script marks
// <body data-figures-rendered="N"> once the browser has laid out N non-empty figures, which the
// browser test reads.
#include <filesystem>
#include <string>
#include <vector>

namespace biax {

class HtmlReport {
 public:
  explicit HtmlReport(std::string title);
  void heading(const std::string& text, int level = 2);
  void paragraph(const std::string& text);     // text is escaped
  void raw_html(const std::string& html);
  // `row_status` per row: "pass", "fail" or "" (colours the row).
  void table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
             const std::vector<std::string>& row_status = {});
  // Inlines <svg_path> (written by write_figure); a missing file becomes a visible placeholder.
  void figure(const std::filesystem::path& svg_path, const std::string& caption);
  // Inlines a PNG (a particle map) as a data URI, so the report stays one self-contained file;
  // a missing file becomes a visible placeholder. Counted apart from the figures.
  void image(const std::filesystem::path& png_path, const std::string& caption, int width_px = 0);
  void preformatted(const std::string& text);
  int figure_count() const { return figures_; }
  int image_count() const { return images_; }
  // Writes atomically.
  void write(const std::filesystem::path& path) const;

 private:
  std::string title_;
  std::string body_;
  int figures_ = 0;
  int images_ = 0;
};

std::string html_escape(const std::string& text);

}  // namespace biax
