// Scene flow between two LiDAR sweeps with a trained FlowNet3D, through sceneflow's C++ API.
//   estimate_flow MODEL.pt SWEEP_T SWEEP_T1 FLOW.npy
#include <cstdio>
#include <exception>

#include "sceneflow/infer/predict.hpp"
#include "sceneflow/io/arrays.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/npy.hpp"
#include "sceneflow/nn/model_file.hpp"

int main(int argc, char** argv) {
  using namespace sceneflow;
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s MODEL.pt SWEEP_T SWEEP_T1 FLOW.npy\n", argv[0]);
    return 2;
  }
  try {
    nn::FlowNet3D model = nn::load_model(argv[1]);
    core::FramePair pair;
    pair.pos1 = io::read_cloud(argv[2]).xyz;  // .bin, .pcd.bin, .ply, .pcd, .npy
    pair.pos2 = io::read_cloud(argv[3]).xyz;
    // The defaults are `sceneflow infer`'s: Protocol::kInterpolate, 2048 farthest-point samples of each frame and
    // the flow interpolated to every point. The paper's KITTI protocol (`eval`'s default) is Protocol::kChunks:
    // consecutive 2048-point windows of both clouds, the tail dropped.
    infer::InferenceOptions options;
    const infer::FlowPrediction prediction = infer::predict_flow(model, pair, options);
    io::write_npy(argv[4], io::array_from_points(prediction.flow));  // [N1,3] float32
    std::printf("%lld points: flow written to %s\n", static_cast<long long>(pair.pos1.rows()), argv[4]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "estimate_flow: %s\n", e.what());
    return 1;
  }
  return 0;
}
