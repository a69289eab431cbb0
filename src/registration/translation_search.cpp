#include "sceneflow/registration/translation_search.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_set>

namespace sceneflow::registration {

namespace {

struct Voxel {
  std::int64_t x, y, z;
};

// 21 bits a coordinate: ±1M voxels, ±260 km at a quarter of a metre.
std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  constexpr std::int64_t kOffset = 1 << 20;
  constexpr std::uint64_t kMask = (1u << 21) - 1;
  return ((static_cast<std::uint64_t>(x + kOffset) & kMask) << 42) |
         ((static_cast<std::uint64_t>(y + kOffset) & kMask) << 21) | (static_cast<std::uint64_t>(z + kOffset) & kMask);
}

std::vector<Voxel> occupied(const core::Points& points, double size) {
  std::unordered_set<std::uint64_t> seen;
  seen.reserve(static_cast<std::size_t>(points.rows()));
  std::vector<Voxel> out;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Voxel v{static_cast<std::int64_t>(std::floor(points(i, 0) / size)),
                  static_cast<std::int64_t>(std::floor(points(i, 1) / size)),
                  static_cast<std::int64_t>(std::floor(points(i, 2) / size))};
    if (seen.insert(pack(v.x, v.y, v.z)).second) out.push_back(v);
  }
  return out;
}

}  // namespace

TranslationSearch search_translation(const core::Points& source, const core::Points& target,
                                     const TranslationSearchOptions& o) {
  TranslationSearch best;
  if (source.rows() == 0 || target.rows() == 0 || o.radius <= 0 || o.voxel <= 0) return best;
  // The best shift so far, in voxels of the current level.
  std::int64_t bx = 0, by = 0, bz = 0;
  double size = o.voxel;
  for (int level = 0; level < std::max(1, o.levels); ++level, size /= 2, bx *= 2, by *= 2, bz *= 2) {
    const std::vector<Voxel> from = occupied(source, size);
    const std::vector<Voxel> to_list = occupied(target, size);
    std::unordered_set<std::uint64_t> to;
    to.reserve(to_list.size() * 2);
    for (const Voxel& v : to_list) to.insert(pack(v.x, v.y, v.z));
    const auto overlap = [&](std::int64_t dx, std::int64_t dy, std::int64_t dz) {
      std::int64_t hits = 0;
      for (const Voxel& v : from) hits += to.count(pack(v.x + dx, v.y + dy, v.z + dz));
      return static_cast<double>(hits) / static_cast<double>(from.size());
    };
    const std::int64_t reach = level == 0 ? static_cast<std::int64_t>(std::floor(o.radius / size)) : 2;
    std::int64_t cx = bx, cy = by, cz = bz;
    double top = -1, top_norm = 0;
    for (std::int64_t dz = cz - o.vertical; dz <= cz + o.vertical; ++dz) {
      for (std::int64_t dx = cx - reach; dx <= cx + reach; ++dx) {
        for (std::int64_t dy = cy - reach; dy <= cy + reach; ++dy) {
          const double score = overlap(dx, dy, dz);
          const double norm = static_cast<double>(dx * dx + dy * dy + dz * dz);
          if (score > top || (score == top && norm < top_norm)) {
            top = score;
            top_norm = norm;
            bx = dx;
            by = dy;
            bz = dz;
          }
        }
      }
    }
    best.overlap = top;
    if (level + 1 == std::max(1, o.levels)) {
      best.overlap_at_zero = overlap(0, 0, 0);
      best.translation = Eigen::Vector3f(static_cast<float>(bx * size), static_cast<float>(by * size),
                                         static_cast<float>(bz * size));
    }
  }
  return best;
}

}  // namespace sceneflow::registration
