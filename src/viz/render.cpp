#include "sceneflow/viz/render.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "png_surface.hpp"
#include "sceneflow/core/error.hpp"

namespace sceneflow::viz {

namespace {

// Pixel position of a point, or nothing when it is behind the camera.
struct Projector {
  virtual ~Projector() = default;
  virtual bool project(const Eigen::Vector3f& p, double& u, double& v, double& depth) const = 0;
};

struct BirdsEye : Projector {
  double x_min, x_max, y_min, y_max, scale, u0, v0;
  bool project(const Eigen::Vector3f& p, double& u, double& v, double& depth) const override {
    u = u0 + (y_max - p.y()) * scale;  // y left -> image left
    v = v0 + (x_max - p.x()) * scale;  // x forward -> image up
    depth = -p.z();                    // higher points drawn last
    return true;
  }
};

struct Pinhole : Projector {
  Eigen::Matrix3f world_to_camera;  // rows: right, down, forward
  Eigen::Vector3f eye;
  double focal, cu, cv;
  bool project(const Eigen::Vector3f& p, double& u, double& v, double& depth) const override {
    const Eigen::Vector3f c = world_to_camera * (p - eye);
    if (c.z() < 0.5f) return false;
    u = cu + focal * c.x() / c.z();
    v = cv + focal * c.y() / c.z();
    depth = c.z();
    return true;
  }
};

std::array<float, 4> layer_extent(const std::vector<CloudLayer>& layers) {
  float x0 = 1e30f, x1 = -1e30f, y0 = 1e30f, y1 = -1e30f;
  for (const auto& layer : layers) {
    for (Eigen::Index i = 0; i < layer.points.rows(); ++i) {
      if (!layer.points.row(i).allFinite()) continue;
      x0 = std::min(x0, layer.points(i, 0));
      x1 = std::max(x1, layer.points(i, 0));
      y0 = std::min(y0, layer.points(i, 1));
      y1 = std::max(y1, layer.points(i, 1));
    }
  }
  if (!(x1 >= x0)) return {-10, 10, -10, 10};
  const float pad = 0.03f * std::max(x1 - x0, y1 - y0) + 0.5f;
  return {x0 - pad, x1 + pad, y0 - pad, y1 + pad};
}

void draw_panel(cairo_t* cr, const Panel& panel, double ox, double oy, int w, int h) {
  const double title_h = panel.view.title.empty() ? 0 : 34;
  const double area_y = oy + title_h, area_h = h - title_h;
  cairo_save(cr);
  cairo_rectangle(cr, ox, area_y, w, area_h);
  cairo_clip(cr);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);

  std::unique_ptr<Projector> projector;
  double metres_per_pixel = 0;
  if (panel.view.kind == ViewKind::kBirdsEye) {
    const auto e = panel.view.extent.value_or(layer_extent(panel.layers));
    auto be = std::make_unique<BirdsEye>();
    be->x_min = e[0], be->x_max = e[1], be->y_min = e[2], be->y_max = e[3];
    be->scale = std::min(w / std::max(1e-3, double(e[3] - e[2])), area_h / std::max(1e-3, double(e[1] - e[0])));
    be->u0 = ox + (w - (e[3] - e[2]) * be->scale) / 2;
    be->v0 = area_y + (area_h - (e[1] - e[0]) * be->scale) / 2;
    metres_per_pixel = 1.0 / be->scale;
    projector = std::move(be);
  } else {
    auto ph = std::make_unique<Pinhole>();
    const Eigen::Vector3f forward = (panel.view.target - panel.view.eye).normalized();
    Eigen::Vector3f right = forward.cross(Eigen::Vector3f::UnitZ());
    if (right.norm() < 1e-6f) right = Eigen::Vector3f::UnitY();
    right.normalize();
    const Eigen::Vector3f down = forward.cross(right);
    ph->world_to_camera.row(0) = right.transpose();
    ph->world_to_camera.row(1) = down.transpose();
    ph->world_to_camera.row(2) = forward.transpose();
    ph->eye = panel.view.eye;
    ph->focal = (w / 2.0) / std::tan(panel.view.field_of_view_degrees * M_PI / 360.0);
    ph->cu = ox + w / 2.0;
    ph->cv = area_y + area_h / 2.0;
    projector = std::move(ph);
  }

  for (const auto& layer : panel.layers) {
    const bool per_point = !layer.colours.empty();
    if (per_point && layer.colours.size() != static_cast<std::size_t>(layer.points.rows())) {
      throw core::Error("render: layer '" + layer.label + "' has " + std::to_string(layer.colours.size()) +
                        " colours for " + std::to_string(layer.points.rows()) + " points");
    }
    if (!per_point) {
      cairo_set_source_rgba(cr, layer.colour[0] / 255.0, layer.colour[1] / 255.0, layer.colour[2] / 255.0, 0.85);
    }
    for (Eigen::Index i = 0; i < layer.points.rows(); ++i) {
      if (!layer.points.row(i).allFinite()) continue;
      double u, v, depth;
      if (!projector->project(layer.points.row(i).transpose(), u, v, depth)) continue;
      double r = layer.point_radius;
      if (panel.view.kind == ViewKind::kPerspective) r = std::clamp(layer.point_radius * 12.0 / depth, 0.6, 3.0);
      if (per_point) {
        const Rgb& c = layer.colours[static_cast<std::size_t>(i)];
        cairo_set_source_rgba(cr, c[0] / 255.0, c[1] / 255.0, c[2] / 255.0, 0.9);
        cairo_rectangle(cr, u - r, v - r, 2 * r, 2 * r);
        cairo_fill(cr);
      } else {
        cairo_rectangle(cr, u - r, v - r, 2 * r, 2 * r);
      }
    }
    if (!per_point) cairo_fill(cr);
  }

  // Legend.
  double ly = area_y + 14;
  for (const auto& layer : panel.layers) {
    if (layer.label.empty()) continue;
    cairo_set_source_rgba(cr, 1, 1, 1, 0.8);
    cairo_rectangle(cr, ox + 8, ly - 9, detail::text_width(cr, layer.label, 14) + 34, 20);
    cairo_fill(cr);
    const Rgb c = layer.colours.empty() ? layer.colour : Rgb{120, 120, 120};
    cairo_set_source_rgb(cr, c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
    cairo_rectangle(cr, ox + 12, ly - 5, 12, 12);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    detail::draw_text(cr, layer.label, ox + 32, ly + 1, 14, 0.0, 0.5);
    ly += 22;
  }
  if (metres_per_pixel > 0) {  // 5 m scale bar, bottom left
    const double len = 5.0 / metres_per_pixel;
    const double x = ox + 16, y = area_y + area_h - 18;
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 3);
    cairo_move_to(cr, x, y);
    cairo_line_to(cr, x + len, y);
    cairo_stroke(cr);
    detail::draw_text(cr, "5 m", x + len + 8, y, 14, 0.0, 0.5);
  }
  cairo_restore(cr);

  if (!panel.view.title.empty()) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    detail::draw_text(cr, panel.view.title, ox + w / 2.0, oy + title_h / 2, 17, 0.5, 0.5, true);
  }
  cairo_set_source_rgb(cr, 0.7, 0.7, 0.7);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, ox + 0.5, oy + 0.5, w - 1, h - 1);
  cairo_stroke(cr);
}

}  // namespace

void write_render_png(const std::vector<Panel>& panels, const std::string& path, int columns, int panel_width,
                      int panel_height) {
  if (panels.empty()) throw core::Error("render: no panels to draw");
  columns = std::max(1, std::min<int>(columns, static_cast<int>(panels.size())));
  const int rows = (static_cast<int>(panels.size()) + columns - 1) / columns;
  auto [surface, context] = detail::make_canvas(columns * panel_width, rows * panel_height);
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const int r = static_cast<int>(i) / columns, c = static_cast<int>(i) % columns;
    draw_panel(context.get(), panels[i], c * panel_width, r * panel_height, panel_width, panel_height);
  }
  detail::write_png(surface.get(), path);
}

std::vector<CloudLayer> pair_layers(const core::Points& pos1, const core::Points& pos2, const core::Points& flow,
                                    const std::string& warped_label, Rgb warped_colour) {
  if (flow.rows() != pos1.rows()) throw core::Error("render: flow rows differ from frame-t points");
  std::vector<CloudLayer> layers(3);
  layers[0].label = "frame t";
  layers[0].points = pos1;
  layers[0].colour = {220, 30, 30};
  layers[1].label = "frame t+1";
  layers[1].points = pos2;
  layers[1].colour = {20, 170, 40};
  layers[2].label = warped_label;
  layers[2].points = pos1 + flow;
  layers[2].colour = warped_colour;
  return layers;
}

}  // namespace sceneflow::viz
