#pragma once
/// A global search for the translation between two sweeps, for a start ICP cannot find from the identity: at
/// highway speed the sensor moves 2.5 m between 10 Hz sweeps, beyond the basin of ICP, whose nearest neighbours
/// then pull every point onto the wrong ring or wall. The search scores every horizontal translation on a grid by
/// how many occupied voxels of the source land on occupied voxels of the target, coarse to fine: on 1 m voxels
/// within the search radius, then on half and quarter voxels around the best. Rotation is left to ICP (a car
/// turns by a degree or less in 0.1 s).

#include <Eigen/Core>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::registration {

struct TranslationSearchOptions {
  double radius = 4.0;  ///< m: the largest translation searched along x and y (0: no search)
  /// m: the voxel of the coarsest level; each finer level halves it and searches ±2 of its voxels around the best
  /// so far.
  double voxel = 1.0;
  int levels = 3;
  /// Vertical translations searched at each level, in voxels either side of the best so far (a grade's step).
  int vertical = 1;
};

struct TranslationSearch {
  Eigen::Vector3f translation = Eigen::Vector3f::Zero();  ///< the best translation, source onto target (m)
  /// Share of the source's occupied voxels of the finest level that land on occupied target voxels.
  double overlap = 0;
  double overlap_at_zero = 0;  ///< the same for no translation
};

/// The translation t for which source + t overlaps `target` most (both [N,3], the same frame's axes). A zero
/// translation for an empty cloud or radius 0; among equal overlaps the one nearest zero wins.
TranslationSearch search_translation(const core::Points& source, const core::Points& target,
                                     const TranslationSearchOptions& options = {});

}  // namespace sceneflow::registration
