#pragma once
// Vector backends of the draw list (render/draw_list.h): the same picture the GL stage draws, as
// SVG or PDF, written by hand (no library: the primitives are few, and both formats are text
// around them).
//
// Both map one pixel to one unit (SVG: user units, width and height in px; PDF: 0.75 pt, i.e.
// 96 pixels per inch), y down as in the list. Discs are circles (the rim a stroke inside the edge),
// segments quads of their half width, colour bars one rectangle per row, clips clip paths. Texts
// are text in the list's font at its em size: in SVG `font-family="DejaVu Sans"` with its
// textLength set to the laid-out width (so a viewer with another font keeps the layout); in PDF the
// TrueType file itself is embedded (FontFile2, Flate-compressed, WinAnsi widths 32..126 from the
// font), so the PDF shows the same glyphs anywhere. Coverage ramps (anti-aliasing) are the
// viewer's. Deterministic: the same list gives the same bytes.

#include <string>

#include "render/draw_list.h"

namespace qs {

/// The list as an SVG 1.1 document.
std::string to_svg(const DrawList& list);

/// The list as a one-page PDF 1.4 document. ParameterError naming the font file if it cannot be
/// read for embedding.
std::string to_pdf(const DrawList& list);

/// "png", "svg" or "pdf" from the file name's extension (case-insensitive); ParameterError naming
/// the file and the allowed extensions otherwise.
std::string image_format(const std::string& path);

/// Writes `bytes` to PATH.tmp-PID and renames it to `path` (a file with the final name is always
/// complete); ParameterError naming the path on failure.
void write_file_atomically(const std::string& path, const std::string& bytes);

}  // namespace qs
