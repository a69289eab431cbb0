// `import sceneflow`: the library's stages over NumPy arrays. The module parses keyword arguments into the
// library's option structs (the same names and defaults as the CLI's flags), releases the GIL while the library
// computes, and turns the library's exceptions into Python exceptions with the same one-line messages.

#include <ATen/Parallel.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "sceneflow/core/error.hpp"
#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/core/version.hpp"
#include "sceneflow/data/features.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/eval/bucketed.hpp"
#include "sceneflow/eval/three_way.hpp"
#include "sceneflow/infer/pipeline.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"
#include "sceneflow/io/sweep_log.hpp"
#include "sceneflow/metrics/flow_metrics.hpp"
#include "sceneflow/nn/model_file.hpp"
#include "sceneflow/registration/fit_quality.hpp"
#include "sceneflow/registration/icp.hpp"
#include "sceneflow/registration/odometry.hpp"

namespace py = pybind11;
using namespace sceneflow;

namespace {

// ------------------------------------------------------------------------------------------------ arrays in/out

// An (N, 3) or (N, >= 3) float32/float64 array as the library's points (the first three columns), refused with a
// one-line message naming `name` when it is not one, is empty or holds NaN/Inf.
core::Points points_from(const py::handle& obj, const std::string& name, bool allow_empty = false) {
  if (!py::isinstance<py::array>(obj)) {
    throw py::type_error(name + ": expected a NumPy array of shape (N, 3), got " +
                         std::string(py::str(obj.get_type().attr("__name__"))));
  }
  const py::array a = py::reinterpret_borrow<py::array>(obj);
  const bool f32 = py::isinstance<py::array_t<float>>(a), f64 = py::isinstance<py::array_t<double>>(a);
  if (!f32 && !f64) {
    throw py::type_error(name + ": dtype " + std::string(py::str(a.dtype())) + " is not float32 or float64");
  }
  if (a.ndim() != 2 || a.shape(1) < 3) {
    std::string shape = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
    throw py::value_error(name + ": shape " + shape + (a.ndim() == 1 ? ",)" : ")") + " is not (N, 3) or (N, >= 3)");
  }
  const py::ssize_t n = a.shape(0);
  if (n == 0 && !allow_empty) throw py::value_error(name + ": the cloud is empty");
  core::Points p(n, 3);
  const auto copy = [&](auto view) {
    for (py::ssize_t i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) {
        const double v = static_cast<double>(view(i, c));
        if (!std::isfinite(v)) {
          throw py::value_error(name + ": row " + std::to_string(i) + " has a non-finite coordinate (NaN or Inf)");
        }
        p(i, c) = static_cast<float>(v);
      }
    }
  };
  if (f32) {
    copy(a.unchecked<float, 2>());
  } else {
    copy(a.unchecked<double, 2>());
  }
  return p;
}

// A 4x4 float array as a matrix (a pose or an ego motion).
Eigen::Matrix4d matrix_from(const py::handle& obj, const std::string& name) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  } catch (const py::error_already_set&) {
  }
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) throw py::value_error(name + ": expected a 4x4 matrix");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      m(r, c) = a.at(r, c);
      if (!std::isfinite(m(r, c))) throw py::value_error(name + ": holds a non-finite value");
    }
  }
  return m;
}

// The points as an (N, 3) float32 array that owns them (no copy).
py::array_t<float> to_array(core::Points&& p) {
  auto* owned = new core::Points(std::move(p));
  py::capsule free(owned, [](void* v) { delete static_cast<core::Points*>(v); });
  return py::array_t<float>({owned->rows(), Eigen::Index{3}},
                            {static_cast<py::ssize_t>(3 * sizeof(float)), static_cast<py::ssize_t>(sizeof(float))},
                            owned->data(), free);
}

// A read-only view of points held by `owner` (a bound object): no copy.
py::array_t<float> view_of(const core::Points& p, const py::object& owner) {
  py::array_t<float> a({p.rows(), Eigen::Index{3}},
                       {static_cast<py::ssize_t>(3 * sizeof(float)), static_cast<py::ssize_t>(sizeof(float))},
                       p.data(), owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::array_t<double> matrix_to_array(const Eigen::Matrix4d& m) {
  py::array_t<double> a({4, 4});
  auto v = a.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v(r, c) = m(r, c);
  return a;
}

template <typename T>
py::array_t<T> vector_to_array(const std::vector<T>& values) {
  py::array_t<T> a(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), a.mutable_data());
  return a;
}

std::vector<std::int32_t> labels_from(const py::handle& obj, const std::string& name, Eigen::Index rows) {
  const auto a = py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1 || a.shape(0) != rows) {
    throw py::value_error(name + ": expected " + std::to_string(rows) + " integer labels, one per point");
  }
  return std::vector<std::int32_t>(a.data(), a.data() + a.shape(0));
}

// A per-point mask (bool or integer, N values) as the library's 0/1 bytes.
std::vector<std::uint8_t> mask_from(const py::handle& obj, const std::string& name, Eigen::Index rows) {
  const auto a = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1 || a.shape(0) != rows) {
    throw py::value_error(name + ": expected a mask of " + std::to_string(rows) + " values, one per point");
  }
  std::vector<std::uint8_t> out(a.data(), a.data() + a.shape(0));
  for (auto& v : out) v = v != 0;
  return out;
}

py::dict fit_to_dict(const registration::RegistrationFit& fit) {
  std::string why;
  const bool poor = registration::is_poor(fit, registration::FitQualityOptions{}, &why);
  py::dict d;
  d["inlier_share"] = fit.inlier_share;
  d["rmse_m"] = fit.rmse;
  d["constraint_xyz"] = py::make_tuple(fit.constraint.x(), fit.constraint.y(), fit.constraint.z());
  d["weakest_constraint"] = fit.weakest;
  d["registered_points"] = fit.source_points;
  d["poor"] = poor;
  if (poor) d["why"] = why;
  return d;
}

io::ReadOptions read_options(bool drop_non_finite) {
  io::ReadOptions o;
  o.drop_non_finite = drop_non_finite;
  return o;
}

py::object json_to_python(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

// ------------------------------------------------------------------------------------------------ bound types

struct Cloud {
  core::PointCloud cloud;
};

struct Pair {
  core::FramePair pair;
};

struct Model {
  std::string path;
  std::shared_ptr<nn::FlowNet3D> net;
};

struct Log {
  std::shared_ptr<io::SweepLog> log;
};

struct FlowEstimate {
  infer::FlowPrediction prediction;
};

py::array_t<bool> bool_array(const std::vector<std::uint8_t>& mask) {
  py::array_t<bool> a(static_cast<py::ssize_t>(mask.size()));
  std::transform(mask.begin(), mask.end(), a.mutable_data(), [](std::uint8_t v) { return v != 0; });
  return a;
}

Pair make_pair(const py::object& pos1, const py::object& pos2, const py::object& flow, const py::object& ego_motion,
               const py::object& dt, const py::object& labels, const py::object& labels2) {
  Pair p;
  p.pair.pos1 = points_from(pos1, "pos1");
  p.pair.pos2 = points_from(pos2, "pos2");
  if (!flow.is_none()) {
    p.pair.flow = points_from(flow, "flow");
    if (p.pair.flow->rows() != p.pair.pos1.rows()) throw py::value_error("flow: needs one row per point of pos1");
  }
  if (!ego_motion.is_none()) p.pair.ego_motion = matrix_from(ego_motion, "ego_motion");
  if (!dt.is_none()) {
    const double v = dt.cast<double>();
    if (!(std::isfinite(v) && v > 0)) throw py::value_error("dt: must be a positive time (s)");
    p.pair.dt = v;
  }
  if (!labels.is_none()) {
    for (const auto& [k, v] : labels.cast<py::dict>()) {
      const std::string key = py::str(k);
      p.pair.labels[key] = labels_from(v, "labels[" + key + "]", p.pair.pos1.rows());
    }
  }
  if (!labels2.is_none()) {
    for (const auto& [k, v] : labels2.cast<py::dict>()) {
      const std::string key = py::str(k);
      p.pair.labels2[key] = labels_from(v, "labels2[" + key + "]", p.pair.pos2.rows());
    }
  }
  return p;
}

py::dict labels_dict(const std::map<std::string, std::vector<std::int32_t>>& labels) {
  py::dict d;
  for (const auto& [k, v] : labels) d[py::str(k)] = vector_to_array(v);
  return d;
}

// ------------------------------------------------------------------------------------------------ the pipeline

// The option structs of `sceneflow infer`, from the keyword arguments of estimate_flow (the CLI's flag names with
// '_' for '-'). Unknown keys are refused, naming them.
struct PipelineArgs {
  infer::PipelineOptions options;
  std::optional<Eigen::Matrix4d> ego_motion_matrix;
};

PipelineArgs pipeline_args(const py::kwargs& kw) {
  PipelineArgs out;
  infer::InferenceOptions& o = out.options.inference;
  infer::RefineOptions& r = out.options.refine;
  std::string ground = "none", ground_flow = "rigid", ego = "none", icp_metric = "point-to-plane";
  std::string protocol = "interpolate", sampling = "fps", refine = "none", features = "none";
  std::string cluster_icp_metric = registration::to_string(r.clusters.icp.metric);
  double height_threshold = -1.4, icp_voxel = 0.0, icp_search = registration::TranslationSearchOptions{}.radius;
  double sweep_rate = 10.0;
  bool deskew_flow = false;
  std::string network_scope = "everywhere";
  o.num_points = 2048;
  o.batch_size = 8;
  for (const auto& [key_handle, value] : kw) {
    const std::string key = py::str(key_handle);
    // A number of the option's own type; a value Python cannot convert raises TypeError naming nothing, so say which.
    const auto set = [&](auto& target) {
      using T = std::remove_reference_t<decltype(target)>;
      try {
        target = value.cast<T>();
      } catch (const py::cast_error&) {
        throw py::type_error(key + ": expected a number, got " + std::string(py::str(value.get_type().attr("__name__"))));
      }
    };
    if (key == "ground") ground = value.cast<std::string>();
    else if (key == "height_threshold") set(height_threshold);
    else if (key == "ground_flow") ground_flow = value.cast<std::string>();
    else if (key == "ego_motion") {
      if (py::isinstance<py::str>(value)) {
        ego = value.cast<std::string>();
      } else {
        out.ego_motion_matrix = matrix_from(value, "ego_motion");
        ego = "poses";
      }
    } else if (key == "icp_metric") icp_metric = value.cast<std::string>();
    else if (key == "icp_voxel") set(icp_voxel);
    else if (key == "icp_search") set(icp_search);
    else if (key == "protocol") protocol = value.cast<std::string>();
    else if (key == "num_points") set(o.num_points);
    else if (key == "sampling") sampling = value.cast<std::string>();
    else if (key == "batch_size") set(o.batch_size);
    else if (key == "seed") set(o.seed);
    else if (key == "max_range") set(o.max_range_m);
    else if (key == "fov") set(o.fov_deg);
    else if (key == "gate_threshold") set(o.gate_threshold);
    else if (key == "passes") set(o.passes);
    else if (key == "network_scope") network_scope = value.cast<std::string>();
    else if (key == "features") features = value.cast<std::string>();
    else if (key == "device") o.device = value.cast<std::string>();
    else if (key == "refine") refine = value.cast<std::string>();
    else if (key == "deskew_flow") deskew_flow = value.cast<bool>();
    else if (key == "sweep_rate") set(sweep_rate);
    else if (key == "tto_steps") set(r.tto.steps);
    else if (key == "tto_lr") set(r.tto.lr);
    else if (key == "tto_batch") set(r.tto.batch_size);
    else if (key == "rigid_surface_distance") set(r.rigid.surface_distance);
    else if (key == "rigid_flow_distance") set(r.rigid.flow_distance);
    else if (key == "cluster_search") set(r.clusters.search_radius);
    else if (key == "cluster_radius") set(r.clusters.cluster_radius);
    else if (key == "cluster_min_points") set(r.clusters.min_cluster_points);
    else if (key == "cluster_max_points") set(r.clusters.max_registered_points);
    else if (key == "cluster_icp_ratio") set(r.clusters.icp_ratio);
    else if (key == "cluster_min_motion") set(r.clusters.min_estimated_motion);
    else if (key == "cluster_max_extent") set(r.clusters.max_extent);
    else if (key == "cluster_split_depth") set(r.clusters.split_depth);
    else if (key == "cluster_static_score") set(r.clusters.static_score);
    else if (key == "cluster_nonrigid_extent") set(r.clusters.nonrigid_extent);
    else if (key == "cluster_nonrigid_distance") set(r.clusters.nonrigid_distance);
    else if (key == "cluster_nonrigid_smoothing") set(r.clusters.nonrigid_smoothing);
    else if (key == "cluster_min_constraint") set(r.clusters.min_constraint);
    else if (key == "cluster_icp_metric") cluster_icp_metric = value.cast<std::string>();
    else throw py::type_error("estimate_flow: unknown option '" + key + "' (see help(sceneflow.estimate_flow))");
  }
  const auto finite = [](double v, const char* name) {
    if (!std::isfinite(v)) throw py::value_error(std::string(name) + ": must be a finite number");
  };
  finite(height_threshold, "height_threshold");
  finite(icp_voxel, "icp_voxel");
  finite(icp_search, "icp_search");
  if (icp_voxel < 0) throw py::value_error("icp_voxel: must be >= 0");
  if (icp_search < 0) throw py::value_error("icp_search: must be >= 0");
  if (o.num_points <= 0) throw py::value_error("num_points: must be positive");
  if (o.batch_size <= 0) throw py::value_error("batch_size: must be positive");
  if (r.clusters.max_registered_points < 0) throw py::value_error("cluster_max_points: must be >= 0");
  if (!(r.clusters.cluster_radius > 0) || !std::isfinite(r.clusters.cluster_radius))
    throw py::value_error("cluster_radius: must be positive");
  o.ground.method = data::parse_ground_removal(ground, "ground");
  o.ground.height_threshold = static_cast<float>(height_threshold);
  o.ground_flow = infer::parse_ground_flow(ground_flow, "ground_flow");
  if (ego == "odometry") {
    throw py::value_error("ego_motion: odometry runs over a sequence: use sceneflow.Odometry for the poses, then pass "
                          "each pair's 4x4 motion as ego_motion");
  }
  o.ego.source = registration::parse_ego_motion(ego, "ego_motion");
  o.ego.icp.metric = registration::parse_icp_metric(icp_metric, "icp_metric");
  o.ego.icp.voxel_size = icp_voxel;
  o.ego.search.radius = icp_search;
  o.protocol = infer::parse_protocol(protocol, "protocol");
  o.sampling = infer::parse_sampling(sampling, "sampling");
  o.features = data::parse_input_features(features, "features");
  r.method = infer::parse_refinement(refine, "refine");
  r.clusters.icp.metric = registration::parse_icp_metric(cluster_icp_metric, "cluster_icp_metric");
  if (deskew_flow) out.options.deskew_sweep_rate_hz = sweep_rate;
  out.options.network_scope = infer::parse_network_scope(network_scope, "network_scope");
  return out;
}

// The pair and the pipeline of an estimate_flow call.
struct Prepared {
  core::FramePair pair;
  std::unique_ptr<infer::Pipeline> pipeline;
};

Prepared prepare(const py::object& pc1, const py::object& pc2, const py::object& model, const py::object& dt,
                 const py::kwargs& kw) {
  Model* m = model.is_none() ? nullptr : model.cast<Model*>();
  PipelineArgs args = pipeline_args(kw);
  Prepared out;
  if (py::isinstance<Pair>(pc1)) {
    if (!pc2.is_none()) throw py::type_error("estimate_flow: give a Pair, or two point arrays");
    out.pair = pc1.cast<Pair&>().pair;
  } else {
    out.pair.pos1 = points_from(pc1, "pc1");
    out.pair.pos2 = points_from(pc2, "pc2");
  }
  if (args.ego_motion_matrix) out.pair.ego_motion = args.ego_motion_matrix;
  if (!dt.is_none()) out.pair.dt = dt.cast<double>();
  if (args.options.inference.ego.source == registration::EgoMotion::kPoses && !out.pair.ego_motion) {
    throw py::value_error("ego_motion: 'poses' needs the pair's poses: pass the 4x4 ego motion as ego_motion");
  }
  out.pipeline = std::make_unique<infer::Pipeline>(std::move(args.options), m ? m->net.get() : nullptr);
  return out;
}

FlowEstimate estimate(const py::object& pc1, const py::object& pc2, const py::object& model, const py::object& dt,
                      const py::kwargs& kw) {
  const Prepared p = prepare(pc1, pc2, model, dt, kw);
  FlowEstimate out;
  py::gil_scoped_release release;
  out.prediction = p.pipeline->run(p.pair);
  return out;
}

// For benchmarks/python_bench.py: the seconds of `repeats` runs of the same pipeline inside the library, with no
// Python between them: what estimate_flow costs beyond it is the module's own overhead.
std::vector<double> pipeline_seconds(const py::object& pc1, const py::object& pc2, const py::object& model,
                                     const py::object& dt, int repeats, const py::kwargs& kw) {
  const Prepared p = prepare(pc1, pc2, model, dt, kw);
  std::vector<double> seconds;
  py::gil_scoped_release release;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    const infer::FlowPrediction prediction = p.pipeline->run(p.pair);
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return seconds;
}

// The points scored by default: those with a known ground truth ("valid", where the pair has it) that are not
// ground ("ground", where the pair has it).
std::vector<std::uint8_t> default_scored(const core::FramePair& pair) {
  std::vector<std::uint8_t> scored(static_cast<std::size_t>(pair.pos1.rows()), 1);
  for (const char* key : {"valid", "ground"}) {
    const auto it = pair.labels.find(key);
    if (it == pair.labels.end()) continue;
    const bool keep_if_set = std::string(key) == "valid";
    for (std::size_t i = 0; i < scored.size(); ++i) {
      if ((it->second[i] != 0) != keep_if_set) scored[i] = 0;
    }
  }
  return scored;
}

std::vector<std::uint8_t> scored_or_default(const Pair& p, const py::object& scored) {
  return scored.is_none() ? default_scored(p.pair) : mask_from(scored, "scored", p.pair.pos1.rows());
}

core::Points flow_for(const Pair& p, const py::object& flow) {
  core::Points f = points_from(flow, "flow");
  if (f.rows() != p.pair.pos1.rows()) throw py::value_error("flow: needs one row per point of the pair's pos1");
  return f;
}

}  // namespace

PYBIND11_MODULE(_sceneflow, m) {
  m.doc() = "sceneflow: scene flow between LiDAR sweeps, over NumPy arrays (the C++ library's stages)";
  m.attr("__version__") = core::version();
  // The CLI's default: every hardware thread (set_num_threads changes it).
  if (const unsigned n = std::thread::hardware_concurrency(); n > 0) at::set_num_threads(static_cast<int>(n));

  static py::exception<core::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<core::FileError> file_error(m, "FileError", error.ptr());
  static py::exception<core::ConfigError> config_error(m, "ConfigError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const core::FileError& e) {
      file_error(e.what());
    } catch (const core::ConfigError& e) {
      config_error(e.what());
    } catch (const core::Error& e) {
      error(e.what());
    }
  });

  m.def("set_num_threads", [](int n) {
    if (n < 1) throw py::value_error("set_num_threads: needs at least 1 thread");
    at::set_num_threads(n);
  }, py::arg("threads"), "Compute threads of the library (LibTorch and the registration's OpenMP loops).");
  m.def("get_num_threads", [] { return at::get_num_threads(); });

  // ---------------------------------------------------------------- clouds, pairs, logs
  py::class_<Cloud>(m, "PointCloud", "A sweep: xyz (N, 3) float32 and per-point fields (intensity, ring, time, ...).")
      .def_property_readonly("xyz", [](py::object self) { return view_of(self.cast<Cloud&>().cloud.xyz, self); },
                             "(N, 3) float32, read-only view")
      .def_property_readonly("fields", [](const Cloud& c) {
        py::dict d;
        for (const auto& [k, v] : c.cloud.fields) d[py::str(k)] = vector_to_array(v);
        return d;
      }, "per-point float32 fields by name (copies)")
      .def("__len__", [](const Cloud& c) { return c.cloud.size(); })
      .def("__repr__", [](const Cloud& c) { return "<sceneflow.PointCloud of " + std::to_string(c.cloud.size()) + " points>"; });

  m.def("read_cloud", [](const std::string& path, bool drop_non_finite) {
    Cloud c;
    {
      py::gil_scoped_release release;
      c.cloud = io::read_cloud(path, read_options(drop_non_finite));
    }
    return c;
  }, py::arg("path"), py::arg("drop_non_finite") = false,
        "Read a sweep (.bin, .pcd.bin, .ply, .pcd, .npy, each also .zst-compressed).");

  m.def("write_cloud", [](const std::string& path, const py::object& xyz, const py::object& fields) {
    Cloud c;
    c.cloud.xyz = points_from(xyz, "xyz");
    if (!fields.is_none()) {
      for (const auto& [k, v] : fields.cast<py::dict>()) {
        const std::string key = py::str(k);
        const auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(v);
        if (!a || a.ndim() != 1 || a.shape(0) != c.cloud.xyz.rows()) {
          throw py::value_error("fields[" + key + "]: expected one value per point");
        }
        c.cloud.fields[key] = std::vector<float>(a.data(), a.data() + a.shape(0));
      }
    }
    py::gil_scoped_release release;
    io::write_cloud(path, c.cloud);
  }, py::arg("path"), py::arg("xyz"), py::arg("fields") = py::none(),
        "Write a sweep; the format follows the extension (.bin, .pcd.bin, .ply, .pcd, .npy).");

  py::class_<Pair>(m, "Pair", "Two consecutive sweeps with what is known about them (ground truth, ego motion, labels).")
      .def(py::init(&make_pair), py::arg("pos1"), py::arg("pos2"), py::arg("flow") = py::none(),
           py::arg("ego_motion") = py::none(), py::arg("dt") = py::none(), py::arg("labels") = py::none(),
           py::arg("labels2") = py::none())
      .def_property_readonly("pos1", [](py::object self) { return view_of(self.cast<Pair&>().pair.pos1, self); })
      .def_property_readonly("pos2", [](py::object self) { return view_of(self.cast<Pair&>().pair.pos2, self); })
      .def_property_readonly("flow", [](py::object self) -> py::object {
        const auto& f = self.cast<Pair&>().pair.flow;
        return f ? py::object(view_of(*f, self)) : py::none();
      }, "ground-truth flow (N1, 3), or None")
      .def_property_readonly("ego_motion", [](const Pair& p) -> py::object {
        return p.pair.ego_motion ? py::object(matrix_to_array(*p.pair.ego_motion)) : py::none();
      }, "4x4 frame-1 to frame-2 sensor coordinates, or None")
      .def_property_readonly("dt", [](const Pair& p) -> py::object {
        return p.pair.dt ? py::object(py::float_(*p.pair.dt)) : py::none();
      })
      .def_property_readonly("labels", [](const Pair& p) { return labels_dict(p.pair.labels); })
      .def_property_readonly("labels2", [](const Pair& p) { return labels_dict(p.pair.labels2); })
      .def_property_readonly("estimates", [](const Pair& p) {
        py::dict d;
        for (const auto& [k, v] : p.pair.estimates) d[py::str(k)] = to_array(core::Points(v));
        return d;
      }, "flows another method stored with the pair (e.g. est_flow), NaN where it has none")
      .def("__repr__", [](const Pair& p) {
        return "<sceneflow.Pair " + std::to_string(p.pair.pos1.rows()) + " -> " + std::to_string(p.pair.pos2.rows()) +
               " points" + (p.pair.flow ? ", labelled" : "") + ">";
      });

  m.def("read_pair", [](const std::string& path, bool drop_non_finite) {
    Pair p;
    {
      py::gil_scoped_release release;
      p.pair = io::read_pair(path, read_options(drop_non_finite));
    }
    return p;
  }, py::arg("path"), py::arg("drop_non_finite") = false,
        "Read a pair file (FlowNet3D KITTI or FlyingThings3D .npz, the Argoverse 2 export pair.npz; .zst too).");
  m.def("write_pair", [](const std::string& path, const Pair& p) {
    py::gil_scoped_release release;
    io::write_kitti_sceneflow(path, p.pair);
  }, py::arg("path"), py::arg("pair"), "Write a pair file in the FlowNet3D KITTI layout (.npz).");

  py::class_<Log>(m, "Log", "A driving log: its sweeps in time order, and the pairs of consecutive sweeps.")
      .def("__len__", [](const Log& l) { return l.log->num_pairs(); }, "the number of pairs")
      .def("__getitem__", [](const Log& l, std::int64_t i) {
        if (i < 0) i += l.log->num_pairs();
        if (i < 0 || i >= l.log->num_pairs()) throw py::index_error("pair " + std::to_string(i) + " is out of range");
        Pair p;
        py::gil_scoped_release release;
        p.pair = l.log->pair(i);
        return p;
      }, py::arg("i"), "pair i: sweeps i and i + 1, with their poses' ego motion and the log's labels")
      .def("sweep", [](const Log& l, std::int64_t i) {
        if (i < 0 || i >= l.log->size()) throw py::index_error("sweep " + std::to_string(i) + " is out of range");
        Cloud c;
        py::gil_scoped_release release;
        c.cloud = l.log->sweep(i);
        return c;
      }, py::arg("i"))
      .def_property_readonly("num_sweeps", [](const Log& l) { return l.log->size(); })
      .def_property_readonly("names", [](const Log& l) {
        std::vector<std::string> names;
        for (const auto& s : l.log->sweeps()) names.push_back(s.name);
        return names;
      })
      .def_property_readonly("poses", [](const Log& l) {
        py::list poses;
        for (const auto& s : l.log->sweeps()) poses.append(s.pose ? py::object(matrix_to_array(*s.pose)) : py::none());
        return poses;
      }, "world-from-sensor 4x4 pose of each sweep, or None")
      .def_property_readonly("format", [](const Log& l) { return io::to_string(l.log->format()); })
      .def_property_readonly("has_poses", [](const Log& l) { return l.log->has_poses(); })
      .def_property_readonly("notes", [](const Log& l) { return l.log->notes(); })
      .def("__repr__", [](const Log& l) {
        return "<sceneflow.Log " + io::to_string(l.log->format()) + " " + l.log->directory() + ": " +
               std::to_string(l.log->size()) + " sweeps>";
      });

  m.def("open_log", [](const std::string& path, const std::optional<std::string>& format,
                       const std::optional<std::string>& scene, bool drop_non_finite) {
    io::LogFormat f;
    if (format) {
      f = io::parse_log_format(*format, "format");
    } else {
      const auto detected = io::detect_log_format(path);
      if (!detected) throw core::FileError(path, "not a driving log (" + io::log_layouts_help() + "); name format=");
      f = *detected;
    }
    Log l;
    py::gil_scoped_release release;
    l.log = std::make_shared<io::SweepLog>(path, f, read_options(drop_non_finite), scene.value_or(""));
    return l;
  }, py::arg("path"), py::arg("format") = py::none(), py::arg("scene") = py::none(), py::arg("drop_non_finite") = false,
        "Open a driving log: an Argoverse 2 log, a nuScenes dataroot (scene= names one of several), a KITTI "
        "odometry sequence or raw drive, or a folder of sweeps (format='sweeps'); iterate it for its pairs.");
  m.def("nuscenes_scenes", &io::nuscenes_scenes, py::arg("dataroot"), "The scene names of a nuScenes dataroot.");

  // ---------------------------------------------------------------- stages
  m.def("ground_mask", [](const py::object& points, const std::string& method, double height_threshold) {
    core::Points p = points_from(points, "points");
    data::GroundRemovalOptions o;
    o.method = data::parse_ground_removal(method, "method");
    if (o.method == data::GroundRemoval::kLabels) throw py::value_error("method: labels need a Pair; use height or ransac");
    o.height_threshold = static_cast<float>(height_threshold);
    data::Indices keep;
    {
      py::gil_scoped_release release;
      keep = data::non_ground(p, o);
    }
    py::array_t<bool> mask(p.rows());
    bool* out = mask.mutable_data();
    std::fill(out, out + p.rows(), true);
    for (const auto i : keep) out[i] = false;
    return mask;
  }, py::arg("points"), py::arg("method") = "ransac", py::arg("height_threshold") = -1.4,
        "Per point, True where it is ground: by a RANSAC plane (ransac), or below height_threshold (height).");

  m.def("estimate_ego_motion", [](const py::object& pc1, const py::object& pc2, const std::string& ground,
                                  double height_threshold, const std::string& icp_metric, double icp_voxel,
                                  double icp_search) {
    core::FramePair pair;
    pair.pos1 = points_from(pc1, "pc1");
    pair.pos2 = points_from(pc2, "pc2");
    data::GroundRemovalOptions g;
    g.method = data::parse_ground_removal(ground, "ground");
    g.height_threshold = static_cast<float>(height_threshold);
    registration::EgoMotionOptions ego;
    ego.source = registration::EgoMotion::kIcp;
    ego.icp.metric = registration::parse_icp_metric(icp_metric, "icp_metric");
    if (!(icp_voxel >= 0) || !(icp_search >= 0)) throw py::value_error("icp_voxel, icp_search: must be >= 0");
    ego.icp.voxel_size = icp_voxel;
    ego.search.radius = icp_search;
    infer::FlowPrediction p;
    {
      py::gil_scoped_release release;
      p = infer::predict_rigid(pair, g, ego);
    }
    return py::make_tuple(matrix_to_array(p.ego_motion->matrix()),
                          p.ego_fit ? py::object(fit_to_dict(*p.ego_fit)) : py::none());
  }, py::arg("pc1"), py::arg("pc2"), py::arg("ground") = "ransac", py::arg("height_threshold") = -1.4,
        py::arg("icp_metric") = "point-to-plane", py::arg("icp_voxel") = 0.0, py::arg("icp_search") = 4.0,
        "The sensor's motion between two sweeps by ICP of their non-ground points: (4x4 frame-1 to frame-2 motion, "
        "its fit as a dict with 'poor' and why).");

  py::class_<registration::Odometry>(m, "Odometry",
                                     "Sequence odometry (KISS-ICP's scheme): register each sweep onto a local map.")
      .def(py::init([](double voxel_size, double source_voxel, double max_range, double min_range, bool deskew) {
             registration::OdometryOptions o;
             o.voxel_size = voxel_size;
             o.source_voxel = source_voxel;
             o.max_range = max_range;
             o.min_range = min_range;
             o.deskew = deskew;
             for (double v : {voxel_size, source_voxel, max_range}) {
               if (!(std::isfinite(v) && v > 0)) throw py::value_error("Odometry: sizes and ranges must be positive");
             }
             return registration::Odometry(o);
           }),
           py::arg("voxel_size") = 1.0, py::arg("source_voxel") = 1.5, py::arg("max_range") = 100.0,
           py::arg("min_range") = 2.0, py::arg("deskew") = false)
      .def("register", [](registration::Odometry& o, const py::object& points) {
        const core::Points p = points_from(points, "points");
        registration::OdometryStep step;
        {
          py::gil_scoped_release release;
          step = o.register_sweep(p);
        }
        return matrix_to_array(step.pose);
      }, py::arg("points"), "Register the next sweep (its sensor frame); returns its world-from-sensor 4x4 pose.")
      .def_property_readonly("poses", [](const registration::Odometry& o) {
        py::list l;
        for (const auto& m4 : o.poses()) l.append(matrix_to_array(m4));
        return l;
      });

  py::class_<Model>(m, "Model", "A FlowNet3D model file (from `sceneflow train`, or the shipped models/*.pt).")
      .def(py::init([](const std::string& path) {
             Model model;
             model.path = path;
             py::gil_scoped_release release;
             model.net = std::make_shared<nn::FlowNet3D>(nn::load_model(path));
             return model;
           }),
           py::arg("path"))
      .def_readonly("path", &Model::path)
      .def("__repr__", [](const Model& m) { return "<sceneflow.Model " + m.path + ">"; });

  py::class_<FlowEstimate>(m, "FlowEstimate", "The flow of every point of frame t, and the ego motion it was made under.")
      .def_property_readonly("flow", [](py::object self) { return view_of(self.cast<FlowEstimate&>().prediction.flow, self); },
                             "(N1, 3) float32, metres per pair: p + flow is the point at t+1 in frame t+1's sensor frame")
      .def_property_readonly("ego_motion", [](const FlowEstimate& e) -> py::object {
        return e.prediction.ego_motion ? py::object(matrix_to_array(e.prediction.ego_motion->matrix())) : py::none();
      })
      .def_property_readonly("ego_fit", [](const FlowEstimate& e) -> py::object {
        return e.prediction.ego_fit ? py::object(fit_to_dict(*e.prediction.ego_fit)) : py::none();
      })
      .def_property_readonly("ground", [](const FlowEstimate& e) { return bool_array(e.prediction.ground); },
                             "per point of frame t: True where the ground removal took it")
      .def_property_readonly("from_network", [](const FlowEstimate& e) {
        return bool_array(e.prediction.from_network.empty()
                              ? std::vector<std::uint8_t>(e.prediction.ground.size(), 0)
                              : e.prediction.from_network);
      }, "per point of frame t: True where the network gave the flow itself (all False without a model)");

  m.def("estimate_flow", &estimate, py::arg("pc1"), py::arg("pc2") = py::none(), py::arg("model") = py::none(),
        py::arg("dt") = py::none(),
        "The scene flow of every point of pc1 towards pc2 (two (N, 3) arrays, or a Pair), as `sceneflow infer` "
        "computes it; keyword options are infer's flags with '_' for '-', with the same defaults.");
  m.def("_pipeline_seconds", &pipeline_seconds, py::arg("pc1"), py::arg("pc2") = py::none(),
        py::arg("model") = py::none(), py::arg("dt") = py::none(), py::arg("repeats") = 5,
        "Seconds of each of `repeats` runs of estimate_flow's pipeline inside the library (benchmarks).");

  // ---------------------------------------------------------------- metrics
  m.def("flow_metrics", [](const py::object& flow, const py::object& truth, const py::object& mask) {
    const core::Points f = points_from(flow, "flow"), t = points_from(truth, "truth");
    if (f.rows() != t.rows()) throw py::value_error("flow, truth: need the same number of rows");
    std::vector<std::uint8_t> m8;
    if (!mask.is_none()) m8 = mask_from(mask, "mask", f.rows());
    const metrics::FlowErrorSums s = metrics::flow_error_sums(f, t, mask.is_none() ? nullptr : &m8);
    py::dict d;
    d["EPE3D"] = s.epe();
    d["ACC05"] = s.acc_strict_rate();
    d["ACC10"] = s.acc_relaxed_rate();
    d["Outliers"] = s.outlier_rate();
    d["points"] = s.count;
    return d;
  }, py::arg("flow"), py::arg("truth"), py::arg("mask") = py::none(),
        "EPE3D (m), ACC(0.05), ACC(0.1) and Outliers (shares) over the points of mask (all by default).");

  m.def("three_way_epe", [](const Pair& p, const py::object& flow, const py::object& scored) -> py::object {
    const core::Points f = flow_for(p, flow);
    const auto s = eval::three_way_sums(p.pair, f, scored_or_default(p, scored));
    return s ? json_to_python(s->to_json()) : py::none();
  }, py::arg("pair"), py::arg("flow"), py::arg("scored") = py::none(),
        "The 2023 Argoverse 2 challenge's three-way EPE of a labelled pair (None without ground truth or foreground "
        "labels). scored defaults to the non-ground points with a known ground truth.");

  m.def("bucketed_epe", [](const Pair& p, const py::object& flow, const py::object& scored) -> py::object {
    const core::Points f = flow_for(p, flow);
    const auto s = eval::bucketed_sums(p.pair, f, scored_or_default(p, scored));
    if (!s) return py::none();
    py::dict d = json_to_python(s->to_json());
    d["mean_dynamic"] = s->mean_dynamic();
    return d;
  }, py::arg("pair"), py::arg("flow"), py::arg("scored") = py::none(),
        "The 2024 Argoverse 2 challenge's bucketed normalized EPE per meta-class (None without ground truth, "
        "classes or an ego motion).");
}
