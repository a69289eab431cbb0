#pragma once
/// Options shared by every reader.

namespace sceneflow::io {

struct ReadOptions {
  /// By default a NaN/Inf coordinate is an error naming the file and array.
  /// When true, such points are dropped instead (in a pair, a frame-1 point
  /// is dropped when its pos1, flow or colour row is non-finite, keeping the
  /// per-point arrays aligned).
  bool drop_non_finite = false;
};

}  // namespace sceneflow::io
