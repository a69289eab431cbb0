#pragma once
/// The configuration of one `sceneflow train` run: data, model, objective, optimiser and schedule, read from
/// JSON (configs/train/*.json plus --set overrides) with every value checked before any training starts.
///
///   {
///     "seed": 0,
///     "data": {"train": [{"path": "...", "kind": "auto", "labels": true, "stride": 1}], "val": [...],
///              (or {"kind": "simulate", "preset": "kitti-like", "seed": 1, "scenes": 100000, "split": "train",
///               "sim": {...}, "labels": true} for pairs simulated on demand), "ego_motion": "none",
///              "val_fraction": 0, "val_scenes": 64, "num_points": 2048, "sampling": "window",
///              "window_start": "random", "window_pairing": "same", "ground": "height", "height_threshold": -1.4,
///              "features": "none", "icp_voxel": 0, "drop_non_finite": false, "cache_size": 100000, "workers": 2,
///              "augment": {"rotate_z_deg": 0, "mirror_prob": 0, "scale": [1, 1]}},
///             (a sequence source also takes "first_sweep": 0, "last_sweep": -1)
///     "model": {FlowNet3DOptions, see flownet3d_options.hpp; omit to take the --init model's options},
///     "init": {"zero_head": false},
///     "objective": {"type": "self_supervised", "supervised_loss": "squared", "w_nn": 1, "w_cycle": 1,
///                   "lambda": 0.5, "flip_prob": 0.5, "w_supervised": 1, "w_gate": 0, "gate_threshold": 0.05,
///                   "gate_shapes_features": false},
///     "optim": {"lr": 1e-4, "beta1": 0.9, "beta2": 0.999, "eps": 1e-8, "weight_decay": 0, "grad_clip": 0,
///               "lr_decay": 1, "lr_decay_every": 0, "lr_min": 0, "warmup_steps": 0,
///               "gate_lr_scale": 10},
///     "schedule": {"steps": 1000, "batch_size": 8, "log_every": 10, "val_every": 250,
///                  "checkpoint_every": 100, "keep_every": 0, "best_metric": "auto"}
///   }

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sceneflow/data/features.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/losses/self_supervised_loss.hpp"
#include "sceneflow/nn/flownet3d_options.hpp"
#include "sceneflow/registration/ego_motion.hpp"

namespace sceneflow::train {

/// What a data source folder holds.
enum class SourceKind {
  kAuto,       ///< pair files when the folder has .npz files, sequences otherwise
  kPairs,      ///< a folder of .npz pair files (KITTI or FlyingThings layout), labeled or not
  kSequences,  ///< a folder of sweeps, or a folder of sequence folders (each a sweep folder or with sweeps/)
  /// Pairs made by the simulator on demand (sim/dataset.hpp), never stored: scene i of `split` of the preset
  /// under `seed`, so a long run sees fresh pairs instead of repeating a small folder.
  kSimulate,
};
SourceKind parse_source_kind(const std::string& text, const std::string& key);
std::string to_string(SourceKind kind);

/// One folder of training or validation data.
struct DataSource {
  std::string path;
  SourceKind kind = SourceKind::kAuto;
  /// Whether the objective may use this source's ground-truth flow. With false (and always for the
  /// self-supervised objective) the flow is dropped as the pair is read and never reaches training.
  bool labels = true;
  std::int64_t stride = 1;  ///< sequences: pairs (t, t + stride)
  /// Sequences: only sweeps first_sweep..last_sweep (0-based, inclusive; -1: to the last) form pairs, so one
  /// drive can give training, validation and test ranges that share no sweep.
  std::int64_t first_sweep = 0;
  std::int64_t last_sweep = -1;
  /// Whether first_sweep / last_sweep cut the sequence.
  bool has_sweep_range() const { return first_sweep != 0 || last_sweep != -1; }
  /// kSimulate: the dataset preset ("kitti-like", "nuscenes-like", "flying"), its seed, the number of
  /// scenes drawn from (each a new pair), the split they come from, and overrides of the preset's settings
  /// (the `simulate --config` keys: "world", "sensor", "dt", "crop_fov_deg", ...).
  std::string preset;
  std::uint64_t sim_seed = 0;
  std::int64_t scenes = 100000;
  std::string split = "train";
  nlohmann::json sim = nlohmann::json::object();
};

/// How the N points per frame the network sees are chosen.
enum class PointSampling {
  /// The same consecutive index window pos1[s:s+N], pos2[s:s+N] in both frames, as the authors' loaders do;
  /// matches the chunk evaluation protocol's point density.
  kWindow,
  kRandom,         ///< independent uniform subsets of each whole frame (matches full-resolution scoring)
  kFarthestPoint,  ///< farthest-point subsets of each whole frame, from a random start
  /// A local patch at the sweep's own density: the N frame-1 points nearest a random frame-1 point and the N
  /// frame-2 points nearest the same place, centred on the frame-1 patch (matches `--protocol patches`).
  kPatch,
};
PointSampling parse_point_sampling(const std::string& text, const std::string& key);
std::string to_string(PointSampling sampling);

/// Where a consecutive window starts.
enum class WindowStart {
  kRandom,   ///< uniform in [0, min(N1,N2) - N]
  kAligned,  ///< a random multiple of N, i.e. one of the evaluation protocol's chunks
};
WindowStart parse_window_start(const std::string& text, const std::string& key);
std::string to_string(WindowStart start);

/// Which frame-2 window goes with the frame-1 window pos1[s:s+N].
enum class WindowPairing {
  kSame,  ///< pos2[s:s+N], the authors' loaders (and the chunk evaluation protocol)
  /// pos2[s2:s2+N] with s2 minimising the mean nearest-neighbour distance from the frame-1 window: for sweeps
  /// whose point orders drift apart between frames (e.g. azimuth-major scans after ground removal). Uses
  /// only the two clouds, never labels.
  kMatched,
};
WindowPairing parse_window_pairing(const std::string& text, const std::string& key);
std::string to_string(WindowPairing pairing);

/// Augmentation of training examples (never of validation ones): one random similarity per example, applied
/// alike to both frames and to the flow, after the points are sampled and centred:
///   p -> s · M · Rz(θ) · p,  θ uniform in ±rotate_z_deg, M = diag(1, -1, 1) with probability mirror_prob,
///   s uniform in [scale_min, scale_max].
/// The sensor's own motion and every object's turn with it, so a small drive shows more motions.
struct AugmentConfig {
  double rotate_z_deg = 0.0;
  double mirror_prob = 0.0;
  double scale_min = 1.0;
  double scale_max = 1.0;

  bool enabled() const { return rotate_z_deg > 0.0 || mirror_prob > 0.0 || scale_min != 1.0 || scale_max != 1.0; }
};

struct DataConfig {
  std::vector<DataSource> train;
  /// Held-out validation scenes. Must not be a test split (a folder named "test" is refused).
  std::vector<DataSource> val;
  /// Share of the training scenes (pair files, or whole sequences) held out for validation, in [0, 0.5].
  double val_fraction = 0.0;
  std::int64_t val_scenes = 64;  ///< at most this many validation pairs per pass (0: all)
  std::int64_t num_points = 2048;
  PointSampling sampling = PointSampling::kWindow;
  /// With sampling "patch" on a labeled pair: the share of patches centred on a moving point, one whose flow
  /// (the residual when compensated) is longer than patch_moving_min_m; the rest, and every unlabeled or
  /// flipped pair, are centred on any frame-1 point. 0: every centre uniform (a sweep's few moving points then
  /// fill about one patch in eight of a kitti-like scene).
  double patch_moving_share = 0.0;
  double patch_moving_min_m = 0.05;
  /// With sampling "patch" on an unlabeled pair, the label-free counterpart: the share of unflipped patches
  /// centred on a frame-1 point that the pair leaves unexplained, one farther than patch_unexplained_min_m
  /// from frame 2's nearest point (after the ego-motion stage, so mostly moving objects; also occlusion edges)
  /// and within patch_unexplained_max_range_m horizontally (sparse far points are far from everything). Such
  /// points are few, so without it most patches hold only static structure that the ego motion already explains.
  double patch_unexplained_share = 0.0;
  double patch_unexplained_min_m = 0.25;
  double patch_unexplained_max_range_m = 35.0;
  /// The share of labeled, unflipped training examples whose frame-1 points are moved by a random fraction a
  /// (uniform in [0, 1), one per example) of their flow, the target being the rest, (1 − a)·flow: the input the
  /// later passes of a multi-pass inference (infer/eval --passes) see, frame 1 brought part of the way. 0: none.
  /// Validation never warps.
  double label_warp_share = 0.0;
  /// Per-point features fed to the network: none (zeros) or color (the pairs' colours; a pair without them is
  /// an error naming its file). The model's in_features must then be 3.
  data::InputFeatures features = data::InputFeatures::kNone;
  WindowStart window_start = WindowStart::kRandom;
  WindowPairing window_pairing = WindowPairing::kSame;
  data::GroundRemovalOptions ground;  ///< default: height threshold -1.4 m
  /// Keep only points within ±crop_fov_deg/2 of the sensor's +x axis in each frame, after ground removal
  /// (e.g. 90 to train 360° sweeps on the front-camera view a KITTI-style test split scores); 360: no crop.
  double crop_fov_deg = 360.0;
  /// Ego-motion compensation after ground removal and the crop (registration/ego_motion.hpp): the network
  /// learns the residual flow on pairs whose frame 2 is mapped into frame 1. none: the paper's setting.
  registration::EgoMotion ego_motion = registration::EgoMotion::kNone;
  /// ego_motion "icp": register one point per voxel of this side (m; 0: every point), as `--icp-voxel`.
  double icp_voxel = 0.0;
  AugmentConfig augment;
  bool drop_non_finite = false;
  std::int64_t cache_size = 100000;  ///< pairs kept in memory after reading and ground removal
  std::int64_t workers = 2;          ///< threads preparing batches while the network computes
};

enum class ObjectiveType {
  kSupervised,      ///< Eq. 1 on labeled pairs
  kSelfSupervised,  ///< w_nn·L_NN + w_cycle·L_cycle, no labels read
  kMixed,           ///< the self-supervised terms on every pair plus w_supervised·Eq. 1 on the labeled ones
};
ObjectiveType parse_objective_type(const std::string& text, const std::string& key);
std::string to_string(ObjectiveType type);

/// The form of the supervised term.
enum class SupervisedLoss {
  kSquared,  ///< Eq. 1, mean ||d* − d̂||² (the paper)
  kEpe,      ///< mean ||d* − d̂||, the EPE3D metric itself (robust; see losses::epe_loss)
  kBerhu,    ///< reverse Huber on the end-point error with threshold berhu_threshold (losses::berhu_loss)
};
SupervisedLoss parse_supervised_loss(const std::string& text, const std::string& key);
std::string to_string(SupervisedLoss loss);

struct ObjectiveConfig {
  ObjectiveType type = ObjectiveType::kSelfSupervised;
  SupervisedLoss supervised_loss = SupervisedLoss::kSquared;
  double berhu_threshold = 0.1;  ///< m; the berHu form's c
  losses::SelfSupervisedLossOptions self_supervised;
  /// Temporal flip: probability that a pair (X, Y) is presented as (Y, X). Applies to pairs trained without
  /// their labels only (a labeled pair has no ground truth for the reverse direction).
  double flip_prob = 0.5;
  double w_supervised = 1.0;  ///< mixed objective: weight of the supervised term
  /// Weight of the motion-gate term (a model with model.motion_gate; supervised or mixed objective): the
  /// binary cross-entropy of each labeled point's gate against "it moves", ||d*|| > gate_threshold. On
  /// ego-compensated pairs d* is the residual, so the gate learns which points move with the world.
  double w_gate = 0.0;
  double gate_threshold = 0.05;  ///< m
  /// Let the gate's gradients (of its own term and of the gated flow) reach the features it shares with the
  /// flow; off, the gate is trained on detached features (nn::FlowNet3DImpl::set_gate_shapes_features).
  bool gate_shapes_features = false;

  bool uses_labels() const { return type != ObjectiveType::kSelfSupervised; }
};

/// Adam (the paper's optimiser) with optional L2 weight decay (added to the gradient, as torch::optim::Adam
/// does), global-norm gradient clipping, a step-wise exponential learning-rate decay and an optional linear
/// warm-up over the run's first steps:
///   lr(step) = max(lr_min, lr · lr_decay^floor((step - 1) / lr_decay_every)) · min(1, step / warmup_steps).
struct OptimConfig {
  double lr = 1e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;
  double grad_clip = 0.0;  ///< max global gradient norm; 0: off
  double lr_decay = 1.0;
  std::int64_t lr_decay_every = 0;  ///< steps; 0: constant learning rate
  double lr_min = 0.0;
  /// Steps of linear warm-up (0: none). Adam starts with empty moments, so a run that starts from trained
  /// weights (`--init`) takes its first steps too large; a warm-up keeps it near its start until they fill.
  std::int64_t warmup_steps = 0;
  /// The motion gate's learning rate as a multiple of the others' (a model with model.motion_gate): a new
  /// gate on a trained network has far to go from its open start.
  double gate_lr_scale = 10.0;

  /// The learning rate used for step `step` (1-based).
  double learning_rate(std::int64_t step) const;
};

/// Which validation number picks model-best.pt.
enum class BestMetric {
  kAuto,  ///< EPE3D when the validation pairs are labeled and the objective uses labels; else the loss
  kEpe,   ///< EPE3D over the validation points (needs labeled validation pairs)
  kLoss,  ///< the objective's loss on the validation pairs
};
BestMetric parse_best_metric(const std::string& text, const std::string& key);
std::string to_string(BestMetric metric);

struct ScheduleConfig {
  std::int64_t steps = 1000;
  std::int64_t batch_size = 8;
  std::int64_t log_every = 10;
  std::int64_t val_every = 250;         ///< 0: no validation
  std::int64_t checkpoint_every = 100;  ///< the last step is always checkpointed
  /// Also keep the model of every keep_every-th step as model-<step>.pt (0: only model-last/-best), e.g. to score
  /// a run's steps afterwards by measures the trainer does not compute.
  std::int64_t keep_every = 0;
  BestMetric best_metric = BestMetric::kAuto;
  /// For a model with a motion gate: validation scores the flow as `--gate-threshold` does at inference, each
  /// point whose gate is below this getting no flow, and picks the best model by that EPE (the soft gate's is
  /// logged beside, as epe_soft). 0: the soft gate as trained.
  double val_gate_threshold = 0.0;
};

/// How a fresh network (no --init, no resume) starts besides model.init_seed.
struct InitConfig {
  /// Zero weights and bias of the last layer (conv 3), so the untrained network predicts zero flow (zero
  /// residual under ego compensation) and learns departures from it.
  bool zero_head = false;
};

/// Arithmetic of training: float32 (the default, as the paper), or float64, ~2.2x slower, for checking
/// numerics (e.g. that a data-parallel run computes what one process does; docs/distributed.md). Model files are
/// always written in float32; checkpoints keep the training precision.
enum class Precision { kFloat32, kFloat64 };

struct TrainConfig {
  std::uint64_t seed = 0;
  Precision precision = Precision::kFloat32;
  InitConfig init;
  DataConfig data;
  /// The network; nullopt when the config has no "model" section (the --init model's options are used).
  std::optional<nn::FlowNet3DOptions> model;
  ObjectiveConfig objective;
  OptimConfig optim;
  ScheduleConfig schedule;
};

/// Reads and checks a config; throws core::ConfigError naming the first unknown key, wrong type or invalid
/// value ("optim.lr: must be a finite number > 0, got -1"). Missing keys keep the defaults above, except
/// data.train, which is required.
TrainConfig train_config_from_json(const nlohmann::json& json);

/// Every value, in the layout train_config_from_json() reads (round-trips).
nlohmann::json train_config_to_json(const TrainConfig& config);

}  // namespace sceneflow::train
