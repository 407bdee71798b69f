// SVG and PDF backends of the draw list (render/vector_out.h).

#include "render/vector_out.h"

#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "render/font.h"
#include "sim/core.h"

namespace qs {

namespace {

std::string num(double v) {  // compact, locale-free, 3 decimals at most
  char b[48];
  std::snprintf(b, sizeof b, "%.3f", v);
  std::string s = b;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  if (s == "-0" || s.empty()) s = "0";
  return s;
}

std::string hex_color(const Rgba& c) {
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", c[0], c[1], c[2]);
  return b;
}

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '&')
      o += "&amp;";
    else if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

// The corners of a segment's quad: p0 - n hw, p1 - n hw, p1 + n hw, p0 + n hw.
std::array<std::array<double, 2>, 4> quad(const Segment& s) {
  const double dx = s.x1 - s.x0, dy = s.y1 - s.y0, len = std::hypot(dx, dy);
  const double ux = len > 0 ? dx / len : 1.0, uy = len > 0 ? dy / len : 0.0;
  const double nx = -uy * s.hw, ny = ux * s.hw;
  return {{{s.x0 - nx, s.y0 - ny}, {s.x1 - nx, s.y1 - ny}, {s.x1 + nx, s.y1 + ny}, {s.x0 + nx, s.y0 + ny}}};
}

}  // namespace

std::string to_svg(const DrawList& list) {
  std::string o;
  o += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  o += "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + std::to_string(list.width) +
       "px\" height=\"" + std::to_string(list.height) + "px\" viewBox=\"0 0 " + std::to_string(list.width) + " " +
       std::to_string(list.height) + "\">\n";
  o += "<defs>\n";
  for (std::size_t b = 0; b < list.batches.size(); ++b) {
    if (!list.batches[b].clip) continue;
    const auto& c = *list.batches[b].clip;
    o += "<clipPath id=\"clip" + std::to_string(b) + "\"><rect x=\"" + num(c[0]) + "\" y=\"" + num(c[1]) +
         "\" width=\"" + num(c[2] - c[0]) + "\" height=\"" + num(c[3] - c[1]) + "\"/></clipPath>\n";
  }
  o += "</defs>\n";
  o += "<rect x=\"0\" y=\"0\" width=\"" + std::to_string(list.width) + "\" height=\"" + std::to_string(list.height) +
       "\" fill=\"" + hex_color(rgba(list.background)) + "\"/>\n";
  for (std::size_t b = 0; b < list.batches.size(); ++b) {
    const DrawBatch& batch = list.batches[b];
    o += "<g id=\"" + xml_escape(batch.name.empty() ? "batch" + std::to_string(b) : batch.name) + "\"";
    if (batch.clip) o += " clip-path=\"url(#clip" + std::to_string(b) + ")\"";
    o += ">\n";
    for (const Disc& d : batch.discs) {
      o += "<circle cx=\"" + num(d.cx) + "\" cy=\"" + num(d.cy) + "\" r=\"" + num(d.r) + "\" fill=\"" +
           hex_color(d.fill) + "\"";
      if (d.rim > 0 && d.r > d.rim / 2) {
        o += "/>\n<circle cx=\"" + num(d.cx) + "\" cy=\"" + num(d.cy) + "\" r=\"" + num(d.r - d.rim / 2) +
             "\" fill=\"none\" stroke=\"" + hex_color(d.rim_color) + "\" stroke-width=\"" + num(d.rim) + "\"";
      }
      o += "/>\n";
    }
    for (const Segment& s : batch.segments) {
      const auto q = quad(s);
      o += "<polygon points=\"";
      for (std::size_t k = 0; k < 4; ++k) {
        if (k) o += ' ';
        o += num(q[k][0]) + "," + num(q[k][1]);
      }
      o += "\" fill=\"" + hex_color(s.color) + "\"/>\n";
    }
    for (const ColorBar& bar : batch.bars) {
      for (int y = bar.y0; y < bar.y1; ++y) {
        o += "<rect x=\"" + num(bar.x0) + "\" y=\"" + num(y) + "\" width=\"" + num(bar.x1 - bar.x0) +
             "\" height=\"1\" fill=\"" + hex_color(rgba(bar.rows[static_cast<std::size_t>(y - bar.y0)])) + "\"/>\n";
      }
    }
    for (const Text& t : batch.texts) {
      const double w = list.font ? list.font->text_width(t.text) : 0;
      o += "<text x=\"" + num(t.x) + "\" y=\"" + num(t.baseline) + "\" font-family=\"DejaVu Sans\" font-size=\"" +
           num(list.font ? list.font->em_px() : 12) + "\" fill=\"" + hex_color(t.color) + "\"";
      if (w > 0) o += " textLength=\"" + num(w) + "\" lengthAdjust=\"spacingAndGlyphs\"";
      o += " xml:space=\"preserve\">" + xml_escape(t.text) + "</text>\n";
    }
    o += "</g>\n";
  }
  o += "</svg>\n";
  return o;
}

namespace {

std::string deflate(const std::string& in) {
  uLongf n = compressBound(static_cast<uLong>(in.size()));
  std::string out(n, '\0');
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(in.data()),
                static_cast<uLong>(in.size()), 9) != Z_OK) {
    throw ParameterError("pdf: zlib compression failed");
  }
  out.resize(n);
  return out;
}

std::string pdf_string(const std::string& s) {
  std::string o = "(";
  for (char c : s) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '(' || c == ')' || c == '\\') o += '\\';
    o += (u >= 32 && u <= 126) ? c : '?';
  }
  return o + ")";
}

std::string pdf_color(const Rgba& c) { return num(c[0] / 255.0) + " " + num(c[1] / 255.0) + " " + num(c[2] / 255.0); }

// A circle of radius r around (cx, cy) as four Bezier arcs.
std::string pdf_circle(double cx, double cy, double r) {
  const double k = 0.5522847498 * r;
  std::string o = num(cx + r) + " " + num(cy) + " m\n";
  o += num(cx + r) + " " + num(cy + k) + " " + num(cx + k) + " " + num(cy + r) + " " + num(cx) + " " + num(cy + r) +
       " c\n";
  o += num(cx - k) + " " + num(cy + r) + " " + num(cx - r) + " " + num(cy + k) + " " + num(cx - r) + " " + num(cy) +
       " c\n";
  o += num(cx - r) + " " + num(cy - k) + " " + num(cx - k) + " " + num(cy - r) + " " + num(cx) + " " + num(cy - r) +
       " c\n";
  o += num(cx + k) + " " + num(cy - r) + " " + num(cx + r) + " " + num(cy - k) + " " + num(cx + r) + " " + num(cy) +
       " c\nh\n";
  return o;
}

}  // namespace

std::string to_pdf(const DrawList& list) {
  const double W = list.width, H = list.height, pt = 0.75;
  std::string c;  // the content stream, in pixels, y down
  c += num(pt) + " 0 0 " + num(-pt) + " 0 " + num(H * pt) + " cm\n";
  c += pdf_color(rgba(list.background)) + " rg\n0 0 " + num(W) + " " + num(H) + " re f\n";
  for (const DrawBatch& b : list.batches) {
    c += "q\n";
    if (b.clip) {
      const auto& k = *b.clip;
      c += num(k[0]) + " " + num(k[1]) + " " + num(k[2] - k[0]) + " " + num(k[3] - k[1]) + " re W n\n";
    }
    for (const Disc& d : b.discs) {
      if (d.rim > 0) {
        c += pdf_color(d.rim_color) + " rg\n" + pdf_circle(d.cx, d.cy, d.r) + "f\n";
        if (d.r > d.rim) c += pdf_color(d.fill) + " rg\n" + pdf_circle(d.cx, d.cy, d.r - d.rim) + "f\n";
      } else {
        c += pdf_color(d.fill) + " rg\n" + pdf_circle(d.cx, d.cy, d.r) + "f\n";
      }
    }
    for (const Segment& s : b.segments) {
      const auto q = quad(s);
      c += pdf_color(s.color) + " rg\n" + num(q[0][0]) + " " + num(q[0][1]) + " m\n";
      for (std::size_t k = 1; k < 4; ++k) c += num(q[k][0]) + " " + num(q[k][1]) + " l\n";
      c += "h f\n";
    }
    for (const ColorBar& bar : b.bars) {
      for (int y = bar.y0; y < bar.y1; ++y) {
        c += pdf_color(rgba(bar.rows[static_cast<std::size_t>(y - bar.y0)])) + " rg\n" + num(bar.x0) + " " + num(y) +
             " " + num(bar.x1 - bar.x0) + " 1 re f\n";
      }
    }
    for (const Text& t : b.texts) {
      if (!list.font) throw ParameterError("pdf: the draw list has texts but no font");
      c += "BT\n/F1 " + num(list.font->em_px()) + " Tf\n" + pdf_color(t.color) + " rg\n1 0 0 -1 " + num(t.x) + " " +
           num(t.baseline) + " Tm\n" + pdf_string(t.text) + " Tj\nET\n";
    }
    c += "Q\n";
  }

  std::vector<std::string> obj;  // objects 1 .. n
  obj.push_back("<< /Type /Catalog /Pages 2 0 R >>");
  obj.push_back("<< /Type /Pages /Kids [3 0 R] /Count 1 >>");
  obj.push_back("<< /Type /Page /Parent 2 0 R /MediaBox [0 0 " + num(W * pt) + " " + num(H * pt) +
                "] /Resources << /Font << /F1 5 0 R >> >> /Contents 4 0 R >>");
  const std::string cz = deflate(c);
  obj.push_back("<< /Length " + std::to_string(cz.size()) + " /Filter /FlateDecode >>\nstream\n" + cz + "\nendstream");
  if (list.font) {
    const Font& f = *list.font;
    std::ifstream in(f.path(), std::ios::binary);
    if (!in) throw ParameterError("font " + f.path() + ": cannot open for embedding (" + std::strerror(errno) + ")");
    const std::string ttf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::string widths;
    for (int ch = 32; ch <= 126; ++ch) {
      if (ch > 32) widths += ' ';
      widths += num(std::round(f.text_width(std::string(1, static_cast<char>(ch))) / f.em_px() * 1000.0));
    }
    const double asc = std::round(f.ascent() / f.em_px() * 1000), desc = std::round(f.descent() / f.em_px() * 1000);
    obj.push_back("<< /Type /Font /Subtype /TrueType /BaseFont /QuicksandText /FirstChar 32 /LastChar 126 /Widths [" +
                  widths + "] /Encoding /WinAnsiEncoding /FontDescriptor 6 0 R >>");
    obj.push_back(
        "<< /Type /FontDescriptor /FontName /QuicksandText /Flags 32 /FontBBox [-1100 -500 2000 1300] "
        "/ItalicAngle 0 /Ascent " +
        num(asc) + " /Descent " + num(desc) + " /CapHeight " + num(asc) + " /StemV 80 /FontFile2 7 0 R >>");
    const std::string fz = deflate(ttf);
    obj.push_back("<< /Length " + std::to_string(fz.size()) + " /Length1 " + std::to_string(ttf.size()) +
                  " /Filter /FlateDecode >>\nstream\n" + fz + "\nendstream");
  } else {
    obj.push_back("<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica >>");  // referenced, never used
  }
  std::string pdf = "%PDF-1.4\n%\xE2\xE3\xCF\xD3\n";
  std::vector<std::size_t> at;
  for (std::size_t k = 0; k < obj.size(); ++k) {
    at.push_back(pdf.size());
    pdf += std::to_string(k + 1) + " 0 obj\n" + obj[k] + "\nendobj\n";
  }
  const std::size_t xref = pdf.size();
  pdf += "xref\n0 " + std::to_string(obj.size() + 1) + "\n0000000000 65535 f \n";
  for (std::size_t a : at) {
    char b[24];
    std::snprintf(b, sizeof b, "%010zu 00000 n \n", a);
    pdf += b;
  }
  pdf += "trailer\n<< /Size " + std::to_string(obj.size() + 1) + " /Root 1 0 R >>\nstartxref\n" + std::to_string(xref) +
         "\n%%EOF\n";
  return pdf;
}

std::string image_format(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (ext == ".png" || ext == ".svg" || ext == ".pdf") return ext.substr(1);
  throw ParameterError(path + ": the extension '" + ext + "' is not an image format; allowed: .png, .svg, .pdf");
}

void write_file_atomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp-" + std::to_string(static_cast<long>(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw ParameterError(path + ": cannot write (" + std::strerror(errno) + ")");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw ParameterError(path + ": writing failed (" + std::strerror(errno) + ")");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw ParameterError(path + ": cannot rename the temporary file into place (" + ec.message() + ")");
  }
}

}  // namespace qs
