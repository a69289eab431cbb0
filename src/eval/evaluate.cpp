#include "sceneflow/eval/evaluate.hpp"

#include <algorithm>
#include <filesystem>
#include <system_error>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/registration/ego_motion.hpp"

namespace sceneflow::eval {

namespace fs = std::filesystem;

namespace {

// Frame-1 prediction flags for a predictor that gives every non-ground point a flow.
infer::FlowPrediction full_resolution(const core::FramePair& pair, const data::Indices& keep1) {
  const std::int64_t n1 = pair.pos1.rows();
  infer::FlowPrediction p;
  p.flow = core::Points::Zero(n1, 3);
  p.predicted.assign(static_cast<std::size_t>(n1), 1);
  p.ground.assign(static_cast<std::size_t>(n1), 1);
  for (std::int64_t i : keep1) p.ground[static_cast<std::size_t>(i)] = 0;
  return p;
}

nlohmann::json sums_to_json(const metrics::FlowErrorSums& s) {
  return {{"points", s.count},
          {"epe", s.epe()},
          {"acc_strict", s.acc_strict_rate()},
          {"acc_relaxed", s.acc_relaxed_rate()},
          {"outliers", s.outlier_rate()}};
}

void add_scene(SubsetSummary& summary, const metrics::FlowErrorSums& scene) {
  summary.per_point.add(scene);
  if (scene.count == 0) return;
  ++summary.scenes;
  summary.scene_epe += scene.epe();
  summary.scene_acc_strict += scene.acc_strict_rate();
  summary.scene_acc_relaxed += scene.acc_relaxed_rate();
  summary.scene_outliers += scene.outlier_rate();
}

void finish(SubsetSummary& summary) {
  if (summary.scenes == 0) return;
  const auto n = static_cast<double>(summary.scenes);
  summary.scene_epe /= n;
  summary.scene_acc_strict /= n;
  summary.scene_acc_relaxed /= n;
  summary.scene_outliers /= n;
}

}  // namespace

Predictor model_predictor(nn::FlowNet3D model, infer::InferenceOptions options) {
  return [model, options](const core::FramePair& pair) mutable { return infer::predict_flow(model, pair, options); };
}

Predictor zero_flow_predictor(data::GroundRemovalOptions ground) {
  return [ground](const core::FramePair& pair) {
    return full_resolution(pair, data::non_ground(pair.pos1, ground, data::ground_labels(pair.labels)));
  };
}

Predictor icp_predictor(data::GroundRemovalOptions ground, registration::EgoMotionOptions ego) {
  ego.source = registration::EgoMotion::kIcp;
  return [ground, ego](const core::FramePair& pair) { return infer::predict_rigid(pair, ground, ego); };
}

Predictor nsfp_predictor(data::GroundRemovalOptions ground, infer::NsfpOptions options) {
  options.validate();
  return [ground, options](const core::FramePair& pair) {
    const data::Indices keep1 = data::non_ground(pair.pos1, ground, data::ground_labels(pair.labels));
    const data::Indices keep2 = data::non_ground(pair.pos2, ground, data::ground_labels(pair.labels2));
    if (keep1.empty() || keep2.empty()) throw core::Error("nsfp: no points left after ground removal");
    infer::FlowPrediction p = full_resolution(pair, keep1);
    const core::Points flow =
        infer::nsfp_flow(core::select_rows(pair.pos1, keep1), core::select_rows(pair.pos2, keep2), options);
    for (std::size_t i = 0; i < keep1.size(); ++i) p.flow.row(keep1[i]) = flow.row(static_cast<Eigen::Index>(i));
    return p;
  };
}

Predictor refined_predictor(Predictor inner, data::GroundRemovalOptions ground, infer::RefineOptions options) {
  return [inner = std::move(inner), ground, options](const core::FramePair& pair) {
    infer::FlowPrediction p = inner(pair);
    infer::refine_prediction(pair, p, ground, options);
    return p;
  };
}

Predictor stored_flow_predictor(data::GroundRemovalOptions ground, std::string name) {
  return [ground, name](const core::FramePair& pair) {
    const auto it = pair.estimates.find(name);
    if (it == pair.estimates.end()) throw core::Error("the pair stores no flow estimate '" + name + "'");
    infer::FlowPrediction p =
        full_resolution(pair, data::non_ground(pair.pos1, ground, data::ground_labels(pair.labels)));
    for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
      if (it->second.row(i).allFinite()) {
        p.flow.row(i) = it->second.row(i);
      } else {
        p.predicted[static_cast<std::size_t>(i)] = 0;
      }
    }
    return p;
  };
}

Predictor constant_flow_predictor(data::GroundRemovalOptions ground, Eigen::Vector3f flow) {
  return [ground, flow](const core::FramePair& pair) {
    infer::FlowPrediction p =
        full_resolution(pair, data::non_ground(pair.pos1, ground, data::ground_labels(pair.labels)));
    p.flow.rowwise() = flow.transpose();
    return p;
  };
}

Eigen::Vector3f mean_flow(const std::vector<std::string>& files, const data::GroundRemovalOptions& ground) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::int64_t count = 0;
  for (const std::string& file : files) {
    const core::FramePair pair = io::read_pair(file);
    if (!pair.flow) throw core::FileError(file, "has no ground-truth flow, which the mean-flow baseline needs");
    const data::Indices keep = data::non_ground(pair.pos1, ground, data::ground_labels(pair.labels));
    for (std::int64_t i : keep) sum += pair.flow->row(i).transpose().cast<double>();
    count += static_cast<std::int64_t>(keep.size());
  }
  if (count == 0) throw core::FileError(files.empty() ? "" : files.front(), "no non-ground point to average the flow of");
  return (sum / static_cast<double>(count)).cast<float>();
}

namespace {

const core::Points& require_flow(const core::FramePair& pair, const char* baseline) {
  if (!pair.flow) throw core::Error(std::string("the ") + baseline + " baseline needs ground-truth flow");
  return *pair.flow;
}

}  // namespace

Predictor oracle_translation_predictor(data::GroundRemovalOptions ground) {
  return [ground](const core::FramePair& pair) {
    const data::Indices keep = data::non_ground(pair.pos1, ground, data::ground_labels(pair.labels));
    infer::FlowPrediction p = full_resolution(pair, keep);
    const core::Points& flow = require_flow(pair, "oracle-translation");
    if (!keep.empty()) p.flow.rowwise() = core::select_rows(flow, keep).colwise().mean();
    return p;
  };
}

Predictor oracle_rigid_predictor(data::GroundRemovalOptions ground, float moving_threshold) {
  return [ground, moving_threshold](const core::FramePair& pair) {
    const data::Indices keep = data::non_ground(pair.pos1, ground, data::ground_labels(pair.labels));
    infer::FlowPrediction p = full_resolution(pair, keep);
    const core::Points& flow = require_flow(pair, "oracle-rigid");
    const MovingMask mask = moving_points(pair, moving_threshold, nullptr);
    data::Indices statics;
    for (std::int64_t i : keep) {
      if (mask.moving.empty() || mask.moving[static_cast<std::size_t>(i)] == 0) statics.push_back(i);
    }
    const core::Points from = core::select_rows(pair.pos1, statics);
    const registration::RigidMotion motion =
        registration::fit_rigid_motion(from, from + core::select_rows(flow, statics));
    p.flow = registration::ego_flow(pair.pos1, motion);
    p.ego_motion = motion;
    return p;
  };
}

nlohmann::json ego_check_to_json(const EgoMotionCheck& check) {
  nlohmann::json j = {{"poor", check.poor}};
  if (check.fit) {
    j["inlier_share"] = check.fit->inlier_share;
    j["rmse_m"] = check.fit->rmse;
    j["constraint_xyz"] = {check.fit->constraint.x(), check.fit->constraint.y(), check.fit->constraint.z()};
    j["weakest_constraint"] = check.fit->weakest;
    j["registered_points"] = check.fit->source_points;
  }
  if (check.error) j["error_m"] = *check.error;
  return j;
}

EgoMotionCheck ego_check_from_json(const nlohmann::json& j) {
  try {
    EgoMotionCheck check;
    check.poor = j.at("poor").get<bool>();
    if (j.contains("inlier_share")) {
      registration::RegistrationFit fit;
      fit.inlier_share = j.at("inlier_share").get<double>();
      fit.rmse = j.at("rmse_m").get<double>();
      const auto& c = j.at("constraint_xyz");
      fit.constraint = Eigen::Vector3d(c.at(0).get<double>(), c.at(1).get<double>(), c.at(2).get<double>());
      fit.weakest = j.at("weakest_constraint").get<double>();
      fit.source_points = j.at("registered_points").get<std::int64_t>();
      check.fit = fit;
    }
    if (j.contains("error_m")) check.error = j.at("error_m").get<double>();
    return check;
  } catch (const nlohmann::json::exception& e) {
    throw core::Error(std::string("malformed ego-motion record: ") + e.what());
  }
}

nlohmann::json SubsetSummary::to_json() const {
  nlohmann::json j = {{"per_point", sums_to_json(per_point)}, {"scenes", scenes}};
  j["per_scene_mean"] = {{"epe", scene_epe},
                         {"acc_strict", scene_acc_strict},
                         {"acc_relaxed", scene_acc_relaxed},
                         {"outliers", scene_outliers}};
  return j;
}

nlohmann::json EvalResult::to_json(bool with_scenes) const {
  nlohmann::json j = {{"scenes", static_cast<std::int64_t>(scenes.size())},
                      {"split_scenes", split_scenes},
                      {"all", all.to_json()},
                      {"moving", moving.to_json()},
                      {"static", statics.to_json()}};
  if (!moving_by_motion.empty()) {
    nlohmann::json bins = nlohmann::json::array();
    for (std::size_t k = 0; k < moving_by_motion.size(); ++k) {
      nlohmann::json b = sums_to_json(moving_by_motion[k]);
      b["from_m"] = kObjectMotionBinEdges[k];
      if (k + 1 < kObjectMotionBinEdges.size()) b["to_m"] = kObjectMotionBinEdges[k + 1];
      bins.push_back(b);
    }
    j["moving_by_object_motion"] = {{"scenes", motion_bin_scenes}, {"bins", bins}};
  }
  if (three_way_scenes > 0) {
    j["three_way"] = three_way.to_json();
    j["three_way"]["scenes"] = three_way_scenes;
  }
  if (bucketed_scenes > 0) {
    j["bucketed"] = bucketed.to_json();
    j["bucketed"]["scenes"] = bucketed_scenes;
  }
  if (label_free_scenes > 0) {
    j["label_free"] = label_free.to_json(LabelFreeOptions{});
    j["label_free"]["scenes"] = label_free_scenes;
  }
  if (ego_fit_scenes > 0 || ego_error_scenes > 0) {
    j["ego_motion"] = {{"fit_scenes", ego_fit_scenes},
                       {"poor_fits", ego_poor},
                       {"mean_inlier_share", ego_inlier_share},
                       {"error_scenes", ego_error_scenes},
                       {"mean_error_m", ego_error},
                       {"wrong_threshold_m", kWrongEgoMotion},
                       {"wrong", ego_wrong},
                       {"wrong_flagged", ego_wrong_flagged}};
  }
  if (with_scenes) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& s : scenes) {
      list.push_back({{"name", s.name},
                      {"motion", to_string(s.motion)},
                      {"all", sums_to_json(s.all)},
                      {"moving", sums_to_json(s.moving)},
                      {"static", sums_to_json(s.statics)}});
      if (s.three_way) list.back()["three_way"] = s.three_way->to_json();
      if (s.bucketed) list.back()["bucketed_mean_dynamic"] = s.bucketed->to_json()["mean_dynamic_normalized_epe"];
      if (s.ego) list.back()["ego_motion"] = ego_check_to_json(*s.ego);
    }
    j["per_scene"] = list;
  }
  return j;
}

SceneResult evaluate_pair(const core::FramePair& pair, const infer::FlowPrediction& p, const EvalOptions& options,
                          const std::string& name) {
  if (!pair.flow) throw core::FileError(name, "has no ground-truth flow to evaluate against");
  const auto n = static_cast<std::size_t>(pair.pos1.rows());
  if (p.flow.rows() != pair.pos1.rows() || p.predicted.size() != n || p.ground.size() != n) {
    throw core::Error(name + ": the prediction does not cover the pair's frame-1 points");
  }
  SceneResult scene;
  scene.name = name;
  std::vector<std::uint8_t> scored(n), moving(n), statics(n);
  // Points whose ground truth is unknown ("valid" 0: occluded in FlyingThings3D, a track that ends in
  // Argoverse 2) are not scored.
  const auto valid = pair.labels.find("valid");
  const bool has_valid = valid != pair.labels.end() && valid->second.size() == n;
  for (std::size_t i = 0; i < n; ++i) scored[i] = p.predicted[i] && !p.ground[i] && (!has_valid || valid->second[i] != 0);
  scene.all = metrics::flow_error_sums(p.flow, *pair.flow, &scored);
  const MovingMask motion = moving_points(pair, options.moving_threshold, &p.ground);
  scene.motion = motion.source;
  if (motion.source != MotionSource::kNone) {
    for (std::size_t i = 0; i < n; ++i) {
      moving[i] = scored[i] && motion.moving[i];
      statics[i] = scored[i] && !motion.moving[i];
    }
    scene.moving = metrics::flow_error_sums(p.flow, *pair.flow, &moving);
    scene.statics = metrics::flow_error_sums(p.flow, *pair.flow, &statics);
    // The sensor's own motion: the pair's poses where it has them (exact), else the rigid motion fitted to the
    // ground truth, which a large moving object can pull away from the exact one.
    const std::optional<registration::RigidMotion> ego =
        pair.ego_motion ? std::optional(registration::RigidMotion::from_matrix(*pair.ego_motion))
                        : fitted_ego_motion(pair, options.moving_threshold, &p.ground);
    if (ego) {
      const core::Points own = pair.pos1 + *pair.flow - static_positions(pair, *ego);
      const std::size_t bins = kObjectMotionBinEdges.size();
      std::vector<std::vector<std::uint8_t>> in_bin(bins, std::vector<std::uint8_t>(n, 0));
      for (std::size_t i = 0; i < n; ++i) {
        if (!moving[i]) continue;
        const double length = own.row(static_cast<Eigen::Index>(i)).norm();
        std::size_t k = 0;
        while (k + 1 < bins && length >= kObjectMotionBinEdges[k + 1]) ++k;
        in_bin[k][i] = 1;
      }
      for (const auto& mask : in_bin)
        scene.moving_by_motion.push_back(metrics::flow_error_sums(p.flow, *pair.flow, &mask));
    }
  }
  scene.three_way = three_way_sums(pair, p.flow, scored, options.three_way);
  scene.bucketed = bucketed_sums(pair, p.flow, scored, options.bucketed);
  scene.ego = check_ego_motion(pair, p, scored, options.ego_fit, true);
  return scene;
}

std::optional<EgoMotionCheck> check_ego_motion(const core::FramePair& pair, const infer::FlowPrediction& p,
                                               const std::vector<std::uint8_t>& scored,
                                               const registration::FitQualityOptions& options, bool with_error) {
  if (!p.ego_motion) return std::nullopt;
  EgoMotionCheck check;
  check.fit = p.ego_fit;
  check.poor = p.ego_fit && registration::is_poor(*p.ego_fit, options);
  if (with_error && pair.ego_motion) {
    const core::Points off =
        p.ego_motion->apply(pair.pos1) - registration::RigidMotion::from_matrix(*pair.ego_motion).apply(pair.pos1);
    double sum = 0;
    std::int64_t count = 0;
    for (Eigen::Index i = 0; i < off.rows(); ++i) {
      if (static_cast<std::size_t>(i) < scored.size() && !scored[static_cast<std::size_t>(i)]) continue;
      sum += off.row(i).norm();
      ++count;
    }
    if (count > 0) check.error = sum / static_cast<double>(count);
  }
  return check;
}

EvalResult summarise(std::vector<SceneResult> scenes) {
  EvalResult r;
  for (const auto& s : scenes) {
    add_scene(r.all, s.all);
    if (s.motion != MotionSource::kNone) {
      ++r.split_scenes;
      add_scene(r.moving, s.moving);
      add_scene(r.statics, s.statics);
    }
    if (!s.moving_by_motion.empty()) {
      ++r.motion_bin_scenes;
      r.moving_by_motion.resize(s.moving_by_motion.size());
      for (std::size_t k = 0; k < s.moving_by_motion.size(); ++k) r.moving_by_motion[k].add(s.moving_by_motion[k]);
    }
    if (s.three_way) {
      ++r.three_way_scenes;
      r.three_way.add(*s.three_way);
    }
    if (s.bucketed) {
      ++r.bucketed_scenes;
      r.bucketed.add(*s.bucketed);
    }
    if (s.label_free) {
      ++r.label_free_scenes;
      r.label_free.add(*s.label_free);
    }
    if (s.ego && s.ego->fit) {
      ++r.ego_fit_scenes;
      r.ego_poor += s.ego->poor ? 1 : 0;
      r.ego_inlier_share += s.ego->fit->inlier_share;
    }
    if (s.ego && s.ego->error) {
      ++r.ego_error_scenes;
      r.ego_error += *s.ego->error;
      const bool wrong = *s.ego->error > kWrongEgoMotion;
      r.ego_wrong += wrong ? 1 : 0;
      r.ego_wrong_flagged += wrong && s.ego->poor ? 1 : 0;
    }
  }
  if (r.ego_fit_scenes > 0) r.ego_inlier_share /= static_cast<double>(r.ego_fit_scenes);
  if (r.ego_error_scenes > 0) r.ego_error /= static_cast<double>(r.ego_error_scenes);
  finish(r.all);
  finish(r.moving);
  finish(r.statics);
  r.scenes = std::move(scenes);
  return r;
}

EvalResult evaluate(const std::vector<std::string>& files, const Predictor& predictor, const EvalOptions& options,
                    const core::ProgressCallback& progress) {
  io::ReadOptions read;
  read.drop_non_finite = options.drop_non_finite;
  std::vector<SceneResult> scenes;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const core::FramePair pair = io::read_pair(files[i], read);
    if (!pair.flow) throw core::FileError(files[i], "has no ground-truth flow to evaluate against");
    infer::FlowPrediction prediction;
    try {
      prediction = predictor(pair);
    } catch (const core::FileError&) {
      throw;
    } catch (const core::Error& e) {
      throw core::FileError(files[i], e.what());
    }
    scenes.push_back(evaluate_pair(pair, prediction, options, fs::path(files[i]).filename().string()));
    if (progress) progress(static_cast<std::int64_t>(i + 1), static_cast<std::int64_t>(files.size()));
  }
  return summarise(std::move(scenes));
}

std::vector<std::string> list_pair_files(const std::string& folder) {
  std::error_code ec;
  const auto status = fs::status(folder, ec);
  if (status.type() == fs::file_type::not_found) throw core::FileError(folder, "no such folder");
  if (status.type() != fs::file_type::directory) throw core::FileError(folder, "is not a folder");
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".npz") files.push_back(entry.path().string());
  }
  if (files.empty()) {
    for (auto it = fs::recursive_directory_iterator(folder, ec); !ec && it != fs::recursive_directory_iterator();
         it.increment(ec)) {
      if (it->is_regular_file() && it->path().extension() == ".npz" &&
          it->path().parent_path().filename() == "ground_truth") {
        files.push_back(it->path().string());
      }
    }
  }
  if (ec) throw core::FileError(folder, "cannot list the folder: " + ec.message());
  if (files.empty()) throw core::FileError(folder, "holds no .npz pair file (nor ground_truth/*.npz below it)");
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace sceneflow::eval
