#pragma once
/// The FlowNet3D FlyingThings3D .npz layout.
///
///   points1     [N1,3] float32 (float64 read)  frame t
///   points2     [N2,3] float32 (float64 read)  frame t+dt
///   color1      [N1,3] float32, optional       FramePair::color1
///   color2      [N2,3] float32, optional       FramePair::color2
///   flow        [N1,3] float32, optional       FramePair::flow
///   valid_mask1 [N1]   bool, optional          FramePair::labels["valid"] (0/1)
///   <name>, <name>2    int32 extra labels as in scene_flow_npz.hpp
///
/// Only points1 and points2 are required on read.

#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io {

/// Reads a FlyingThings-layout pair file; errors as read_kitti_sceneflow.
core::FramePair read_flyingthings(const std::string& path, const ReadOptions& options = {});

/// Writes `pair` in the FlyingThings layout (deflated), atomically;
/// labels["valid"] becomes valid_mask1 (nonzero -> true).
void write_flyingthings(const std::string& path, const core::FramePair& pair);

/// The pair held by an already-parsed FlyingThings-layout archive.
core::FramePair flyingthings_from_npz(const NpzArchive& archive, const std::string& path,
                                      const ReadOptions& options = {});

/// The archive write_flyingthings writes.
NpzArchive flyingthings_to_npz(const core::FramePair& pair, const std::string& path);

}  // namespace sceneflow::io
