#include "png_surface.hpp"

#include <cstdint>
#include <vector>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"

namespace sceneflow::viz::detail {

std::pair<Surface, Context> make_canvas(int width, int height) {
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384) {
    throw core::Error("image size " + std::to_string(width) + "x" + std::to_string(height) + " is out of range");
  }
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height));
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) throw core::Error("cannot create an image surface");
  Context cr(cairo_create(surface.get()));
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  return {std::move(surface), std::move(cr)};
}

void write_png(cairo_surface_t* surface, const std::string& path) {
  std::vector<std::uint8_t> bytes;
  const auto append = [](void* closure, const unsigned char* data, unsigned int length) -> cairo_status_t {
    auto* out = static_cast<std::vector<std::uint8_t>*>(closure);
    out->insert(out->end(), data, data + length);
    return CAIRO_STATUS_SUCCESS;
  };
  cairo_surface_flush(surface);
  if (cairo_surface_write_to_png_stream(surface, append, &bytes) != CAIRO_STATUS_SUCCESS) {
    throw core::FileError(path, "PNG encoding failed");
  }
  io::write_file_atomically(path, bytes);
}

namespace {
void select_font(cairo_t* cr, double size, bool bold) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}
}  // namespace

double text_width(cairo_t* cr, const std::string& text, double size, bool bold) {
  select_font(cr, size, bold);
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  return extents.x_advance;
}

void draw_text(cairo_t* cr, const std::string& text, double x, double y, double size, double align_x,
               double align_y, bool bold) {
  select_font(cr, size, bold);
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  // DejaVu Sans capitals are about 0.73 em tall: align_y 0 puts the baseline
  // at y, 0.5 centres the capitals on y, 1 hangs them from y.
  cairo_move_to(cr, x - align_x * extents.x_advance, y + align_y * 0.73 * size);
  cairo_show_text(cr, text.c_str());
}

}  // namespace sceneflow::viz::detail
