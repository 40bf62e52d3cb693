#include "biax/common/html_report.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "biax/common/atomic_file.h"

namespace biax {

std::string html_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

HtmlReport::HtmlReport(std::string title) : title_(std::move(title)) {}

void HtmlReport::heading(const std::string& text, int level) {
  const char digit = static_cast<char>('0' + std::clamp(level, 1, 4));
  body_.append("<h").append(1, digit).append(">").append(html_escape(text)).append("</h").append(1, digit).append(">\n");
}

void HtmlReport::paragraph(const std::string& text) { body_ += "<p>" + html_escape(text) + "</p>\n"; }

void HtmlReport::raw_html(const std::string& html) { body_ += html + "\n"; }

void HtmlReport::table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                       const std::vector<std::string>& row_status) {
  std::ostringstream t;
  t << "<table><thead><tr>";
  for (const auto& h : header) t << "<th>" << html_escape(h) << "</th>";
  t << "</tr></thead><tbody>\n";
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const std::string status = r < row_status.size() ? row_status[r] : "";
    t << "<tr" << (status.empty() ? "" : " class=\"" + status + "\"") << ">";
    for (const auto& cell : rows[r]) t << "<td>" << html_escape(cell) << "</td>";
    t << "</tr>\n";
  }
  t << "</tbody></table>\n";
  body_ += t.str();
}

void HtmlReport::figure(const std::filesystem::path& svg_path, const std::string& caption) {
  ++figures_;
  std::string svg;
  std::ifstream in(svg_path);
  if (in) {
    std::stringstream buffer;
    buffer << in.rdbuf();
    svg = buffer.str();
    // Drop the XML prologue and DOCTYPE: inline SVG starts at <svg.
    const auto start = svg.find("<svg");
    svg = start == std::string::npos ? std::string() : svg.substr(start);
  }
  if (svg.empty())
    svg = "<p class=\"missing\">figure not rendered (is gnuplot installed?): " + html_escape(svg_path.string()) + "</p>";
  body_ += "<figure class=\"biax-figure\">" + svg + "<figcaption>" + html_escape(caption) +
           " <span class=\"files\">(data and gnuplot script: " + html_escape(svg_path.stem().string()) +
           ".dat, .gp)</span></figcaption></figure>\n";
}

namespace {
std::string base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned a = static_cast<unsigned char>(bytes[i]);
    const unsigned b = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0u;
    const unsigned c = i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0u;
    const unsigned v = (a << 16) | (b << 8) | c;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[v & 63] : '=';
  }
  return out;
}
}  // namespace

void HtmlReport::image(const std::filesystem::path& png_path, const std::string& caption, int width_px) {
  ++images_;
  std::ifstream in(png_path, std::ios::binary);
  std::string bytes;
  if (in) {
    std::stringstream buffer;
    buffer << in.rdbuf();
    bytes = buffer.str();
  }
  const std::string width = width_px > 0 ? " style=\"width:" + std::to_string(width_px) + "px\"" : "";
  const std::string body = bytes.empty() ? "<p class=\"missing\">image missing: " + html_escape(png_path.string()) + "</p>"
                                         : "<img class=\"biax-map\"" + width + " alt=\"" + html_escape(caption) +
                                               "\" src=\"data:image/png;base64," + base64(bytes) + "\">";
  body_ += "<figure class=\"biax-image\">" + body + "<figcaption>" + html_escape(caption) + "</figcaption></figure>\n";
}

void HtmlReport::preformatted(const std::string& text) { body_ += "<pre>" + html_escape(text) + "</pre>\n"; }

void HtmlReport::write(const std::filesystem::path& path) const {
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << html_escape(title_)
       << "</title>\n<style>\n"
          "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222;line-height:1.4}\n"
          "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px;text-align:right}\n"
          "th{background:#eee}tr.pass td{background:#e6f4e6}tr.fail td{background:#f8e0e0}\n"
          "figure{margin:1.5em 0}figure svg{max-width:100%;height:auto}figure img{max-width:100%;height:auto}\n"
          ".maps{display:flex;flex-wrap:wrap;gap:8px}.maps figure{margin:0.5em 0;width:260px}\n"
          "figcaption{font-size:90%;color:#555}\n"
          ".files{color:#999}pre{background:#f6f6f6;padding:1em;overflow-x:auto;font-size:85%}\n"
          ".missing{color:#b00}\n</style></head>\n<body>\n<h1>"
       << html_escape(title_) << "</h1>\n"
       << body_
       << "<script>\n// Marks how many figures the browser laid out with a non-empty box (read by the browser test).\n"
          "window.addEventListener('load',function(){var n=0;document.querySelectorAll('figure.biax-figure svg')"
          ".forEach(function(s){var b=s.getBoundingClientRect();if(b.width>10&&b.height>10&&s.querySelector('path,polyline,line'))n++;});"
          "document.body.setAttribute('data-figures-rendered',String(n));"
          "var m=0;document.querySelectorAll('figure.biax-image img').forEach(function(i){if(i.complete&&i.naturalWidth>0)m++;});"
          "document.body.setAttribute('data-images-rendered',String(m));});\n</script>\n</body></html>\n";
  write_file_atomic(path, html.str());
}

}  // namespace biax
