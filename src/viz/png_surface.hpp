#pragma once
// A cairo image surface with a RAII owner, written to PNG atomically.

#include <cairo.h>

#include <memory>
#include <string>

namespace sceneflow::viz::detail {

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

/// A white ARGB surface of the given size and a context on it; throws core::Error on failure.
std::pair<Surface, Context> make_canvas(int width, int height);

/// Encodes the surface as PNG and writes it through io::write_file_atomically.
void write_png(cairo_surface_t* surface, const std::string& path);

/// Text in DejaVu Sans. align_x: 0 left, 0.5 centred, 1 right of x; align_y:
/// 0 baseline at y, 0.5 capitals centred on y, 1 capitals hanging from y.
void draw_text(cairo_t* cr, const std::string& text, double x, double y, double size, double align_x = 0.0,
               double align_y = 0.0, bool bold = false);
double text_width(cairo_t* cr, const std::string& text, double size, bool bold = false);

}  // namespace sceneflow::viz::detail
