#pragma once
/// The Argoverse 2 object categories, in the order of their indices: alphabetical by name, as the sensor
/// dataset's annotations and the ZeroFlow / ICP-Flow exports number them (-1 is background).

#include <cstdint>
#include <string>
#include <vector>

namespace sceneflow::io {

/// "ANIMAL", "ARTICULATED_BUS", ..., "WHEELED_RIDER" (30 names).
const std::vector<std::string>& av2_category_names();

/// The index of a category name, or -1 for a name that is not an Argoverse 2 category.
std::int32_t av2_category_index(const std::string& name);

}  // namespace sceneflow::io
