#pragma once
/// The FlowNet3D / "Just Go with the Flow" KITTI scene-flow .npz layout.
///
///   pos1    [N1,3]  float32 (float64 accepted on read)  frame t, sensor frame at t
///   pos2    [N2,3]  float32 (float64 accepted on read)  frame t+dt, sensor frame at t+dt
///   gt      [N1,3]  float32 (float64 accepted on read)  pos1 + gt = position at t+dt;
///                   absent in unlabeled files (FramePair::flow empty)
///   color1  [N1,3]  float32, optional (FramePair::color1)
///   color2  [N2,3]  float32, optional (FramePair::color2)
///   <name>  [N1]    int32 written; any integer/bool dtype read: FramePair::labels[name]
///                   (e.g. "ground", "object_id", "class", "occluded")
///   <name>2 [N2]    int32 written; any integer/bool dtype read: FramePair::labels2[name]
///                   (e.g. "ground2" for labels2["ground"])
///
/// On read, an extra 1-D integer/bool array whose name ends in "2" and whose
/// length is N2 goes to labels2 (suffix removed); otherwise, if its length is
/// N1, it goes to labels under its full name. When N1 == N2 a frame-1 label
/// whose name ends in "2" is therefore read back as a frame-2 label; the
/// writer refuses a labels/labels2 pair of names that would share an array.
/// A 1-D integer array matching neither length is an error; arrays of any
/// other kind (float 1-D, n-d besides the above, scalars) are ignored.

#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io {

/// Reads a KITTI-layout pair file. Throws core::FileError (path + the array
/// and reason) on missing/mis-shaped/mistyped arrays, mismatched lengths,
/// empty clouds and non-finite values (unless options.drop_non_finite).
core::FramePair read_kitti_sceneflow(const std::string& path, const ReadOptions& options = {});

/// Writes `pair` in the KITTI layout (deflated), atomically. `flow` is
/// optional (unlabeled pair). Throws core::FileError on inconsistent lengths.
void write_kitti_sceneflow(const std::string& path, const core::FramePair& pair);

/// The pair held by an already-parsed KITTI-layout archive; `path` names it in errors.
core::FramePair kitti_sceneflow_from_npz(const NpzArchive& archive, const std::string& path,
                                         const ReadOptions& options = {});

/// The archive write_kitti_sceneflow writes; `path` names the file in errors.
NpzArchive kitti_sceneflow_to_npz(const core::FramePair& pair, const std::string& path);

}  // namespace sceneflow::io
