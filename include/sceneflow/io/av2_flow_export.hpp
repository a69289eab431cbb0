#pragma once
/// The Argoverse 2 pair files that the ZeroFlow and ICP-Flow tools export (one .npz per pair):
///
///   pc1, pc2             [M,3] float  the two sweeps; rows past each sweep's end are NaN. Ego motion is removed:
///                                     pc1 is expressed in pc2's frame, so a static point has zero flow
///   gt_flow_0_1          [M,3] float  ground-truth flow of pc1 to time 1 (gt_flow_1_0, of pc2 back, is not read)
///   pc1_flows_valid_idx  [V]   int    rows of pc1 with a valid flow (the annotated area); pc2_flows_valid_idx
///                                     likewise for pc2 (not needed)
///   pc1_classes          [M]   int    Argoverse 2 category: -1 background, 0..29 the categories in alphabetical
///                                     order of their names (eval/categories.hpp); pc2_classes for pc2
///   ground1, ground2     [M]          non-zero where the point is ground (the map's ground-height raster)
///   est_flow             [V,3] float  optional: another method's prediction for the valid rows of pc1
///
/// Read as a FramePair: pos1 and pos2 are the finite rows; flow is gt_flow_0_1 (zero on rows outside the valid
/// set, whose flow the file need not hold); labels "valid" (1 on the valid rows), "ground", "av2_category" and
/// "foreground" (an annotated object: category >= 0); labels2 "ground" and "av2_category"; the identity ego
/// motion and dt = 0.1 s (10 Hz); estimates["est_flow"] on the valid rows, NaN elsewhere.

#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io {

/// True when the archive has the export's frame arrays ("pc1" and "pc2").
bool is_av2_flow_export(const NpzArchive& archive);

/// The pair of an export archive. Throws core::FileError naming `path` and the array for a missing, mis-shaped
/// or mistyped array, a valid row out of range or not finite, inconsistent lengths and empty sweeps.
core::FramePair av2_flow_export_from_npz(const NpzArchive& archive, const std::string& path,
                                         const ReadOptions& options = {});

}  // namespace sceneflow::io
