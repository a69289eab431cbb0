#pragma once
// The logic shared by the two pair layouts (KITTI scene flow, FlyingThings3D):
// they differ only in array names.

#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io::detail {

struct PairArrayNames {
  const char* pos1;
  const char* pos2;
  const char* flow;
  const char* color1;
  const char* color2;
  const char* valid;  ///< bool [N1] array read into labels["valid"]; nullptr when the layout has none
};

inline constexpr PairArrayNames kKittiNames{"pos1", "pos2", "gt", "color1", "color2", nullptr};
inline constexpr PairArrayNames kFlyingThingsNames{"points1", "points2", "flow", "color1", "color2", "valid_mask1"};

core::FramePair pair_from_archive(const NpzArchive& archive, const std::string& path, const ReadOptions& options,
                                  const PairArrayNames& names);

NpzArchive pair_to_archive(const core::FramePair& pair, const std::string& path, const PairArrayNames& names);

}  // namespace sceneflow::io::detail
