#include "cli_support.hpp"

#include "sceneflow/nn/allocator.hpp"

#include <ATen/Parallel.h>
#include <fmt/core.h>
#include <unistd.h>

#include <cstdio>
#include <thread>

namespace sceneflow::cli {

void configure_threads(const GlobalOptions& options) { nn::configure_threads(options.threads); }

std::string checked_device(const GlobalOptions& options) {
  const std::string& d = options.device;
  if (d == "cpu" || d == "cuda" || (d.rfind("cuda:", 0) == 0 && d.size() > 5 &&
                                    d.find_first_not_of("0123456789", 5) == std::string::npos)) {
    return d;
  }
  throw CLI::ValidationError("--device", "expected cpu, cuda or cuda:N, got '" + d + "'");
}

ProgressDisplay::ProgressDisplay(std::string label, const GlobalOptions& options)
    : label_(std::move(label)),
      enabled_(!options.quiet && (options.progress || isatty(fileno(stderr)) != 0)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_ - std::chrono::seconds(1)) {}

ProgressDisplay::~ProgressDisplay() { finish(); }

void ProgressDisplay::update(std::int64_t done, std::int64_t total) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (done < total && now - last_draw_ < std::chrono::milliseconds(200)) return;
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  std::string eta = "--:--";
  if (rate > 0 && total >= done) {
    const auto left = static_cast<long>((static_cast<double>(total - done)) / rate);
    eta = fmt::format("{}:{:02d}", left / 60, left % 60);
  }
  const bool is_tty = isatty(fileno(stderr)) != 0;
  fmt::print(stderr, "{}{}  {}/{}  {:.2f}/s  ETA {}{}", is_tty ? "\r\033[K" : "", label_, done, total, rate,
             eta, is_tty ? "" : "\n");
  std::fflush(stderr);
  open_line_ = is_tty;
}

core::ProgressCallback ProgressDisplay::callback() {
  return [this](std::int64_t done, std::int64_t total) { update(done, total); };
}

void ProgressDisplay::finish() {
  if (open_line_) {
    fmt::print(stderr, "\n");
    open_line_ = false;
  }
}

void add_network_domain_options(CLI::App* cmd, double& max_range_m, double& fov_deg) {
  cmd->add_option("--max-range", max_range_m,
                  "Feed the network only points within this horizontal range (m; 0: all), as its training data "
                  "was cropped; the others get the ego flow (with --ego-motion) or the ground's rule")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--fov", fov_deg, "Feed the network only points within this forward field of view (deg; 360: all)")
      ->check(CLI::Range(1.0, 360.0))
      ->capture_default_str();
}

void add_refinement_options(CLI::App* cmd, infer::RefineOptions& refine) {
  infer::TestTimeOptions& tto = refine.tto;
  cmd->add_option("--tto-steps", tto.steps, "Adam steps of --refine tto on each pair")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--tto-lr", tto.lr, "Learning rate of --refine tto")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--tto-batch", tto.batch_size, "Examples of the pair per step of --refine tto")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-search", refine.clusters.search_radius,
                  "--refine clusters: also start each cluster's ICP from the frame-2 clusters of similar size within "
                  "this distance (m; 0: only from the estimate), for objects moving beyond ICP's reach")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

}  // namespace sceneflow::cli
