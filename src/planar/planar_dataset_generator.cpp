#include "graspldm_ros/planar/planar_dataset_generator.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include "graspldm_ros/data/resumable_runner.h"
#include "graspldm_ros/core/yaml_util.h"
#include "graspldm_ros/data/grasp_sampler.h"
#include "graspldm_ros/report/progress.h"
#include "graspldm_ros/sim/depth_noise.h"
#include "graspldm_ros/sim/depth_renderer.h"
#include "graspldm_ros/sim/object_set.h"
#include "graspldm_ros/sim/resting_poses.h"

namespace graspldm_ros::planar {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using YamlMap = core::yaml::Map<PlanarGenerationError>;
constexpr double kPi = 3.14159265358979323846;

// Independent random streams of one object.
constexpr std::uint64_t kSceneStream = 1;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// CPU time of the calling thread, s: the stage times count one core's work, not the wall
/// time that other processes on a shared machine stretch.
double threadSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string resolveIn(const std::string& path, const std::vector<std::string>& bases) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  for (const std::string& base : bases) {
    const fs::path candidate = fs::path(base) / path;
    std::error_code ec;
    if (fs::exists(candidate, ec)) return candidate.lexically_normal().string();
  }
  return path;
}

void saveMeshAtomically(const core::Mesh& mesh, const std::string& path) {
  const std::string tmp = path + ".tmp";
  mesh.save(tmp);
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw PlanarGenerationError("cannot rename '" + tmp + "' to '" + path + "'");
}

/// The mesh's bottom-centre frame: what the library's meshes use (resting upright on z = 0).
Eigen::Isometry3d uprightPose(const core::Mesh& mesh) {
  const Eigen::AlignedBox3d box = mesh.boundingBox();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(-box.center().x(), -box.center().y(), -box.min().z());
  return t;
}

/// One candidate before ranking.
struct Candidate {
  PlanarGrasp grasp;
  double score = 0.0;  ///< lower is better
  long long cell = 0;  ///< centre cell, for spreading the trials over the object
};

}  // namespace

PlanarStageTimes& PlanarStageTimes::operator+=(const PlanarStageTimes& o) {
  mesh += o.mesh;
  render += o.render;
  candidates += o.candidates;
  prefilter += o.prefilter;
  trials += o.trials;
  writing += o.writing;
  return *this;
}

std::string PlanarRunSummary::describe() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(2);
  const double gen_images = std::max<double>(1.0, static_cast<double>(images));
  const double t = times.total();
  out << "stage times (s of one core, generated objects): mesh " << times.mesh << ", render "
      << times.render << ", candidates " << times.candidates << ", pre-filter (FCL) "
      << times.prefilter << ", trials (Bullet) " << times.trials << ", writing " << times.writing
      << "; total " << t << " = " << t / gen_images << " s per image\n";
  out << "images " << images << ", successes " << successes << " (" << successes / gen_images
      << " per image), labels " << labels << " (" << labels / gen_images
      << " per image), Bullet trials " << simulated << " ("
      << (simulated ? 1000.0 * times.trials / simulated : 0.0) << " ms each), trial success "
      << (labels ? 100.0 * successes / labels : 0.0) << " %, candidates " << candidates << "\n";
  out << "labels by outcome:";
  for (std::size_t o = 0; o < outcomes.size(); ++o) {
    out << " " << toString(static_cast<PlanarOutcome>(o)) << " " << outcomes[o];
  }
  out << "\n";
  return out.str();
}

// ---- config -------------------------------------------------------------------------------------

PlanarDatasetConfig PlanarDatasetConfig::fromYamlFile(const std::string& path,
                                                      const std::string& package_dir,
                                                      const std::string& object_root) {
  PlanarDatasetConfig c;
  {
    std::ifstream in(path);
    if (!in)
      throw PlanarGenerationError("planar dataset config " + path + ": cannot read the file");
    std::ostringstream text;
    text << in.rdbuf();
    c.yaml_text = text.str();
  }
  YamlMap root = YamlMap::loadString(c.yaml_text, "planar dataset config", path);
  const std::string config_dir = fs::path(path).parent_path().string();
  // objects: the library's keys (data/object_library.h), plus meshes.
  if (root.has("objects")) {
    YAML::Emitter e;
    e << YAML::BeginMap << YAML::Key << "objects" << YAML::Value << root.node()["objects"]
      << YAML::EndMap;
    try {
      c.objects = data::ObjectLibraryConfig::fromYamlString(e.c_str());
    } catch (const data::ObjectLibraryError& err) {
      throw PlanarGenerationError("planar dataset config " + path + ": " + err.what());
    }
    YamlMap objects = root.section("objects");
    for (const auto& kv : root.node()["objects"]) {
      const std::string key = kv.first.as<std::string>();
      if (key != "meshes") objects.value(key);
    }
    if (objects.has("meshes")) {
      YamlMap m = objects.section("meshes");
      std::string set;
      const bool has_set = m.read("set", set);
      const YAML::Node list = m.value("list");
      m.read("root", c.meshes.root);
      m.finish();
      if (has_set == list.IsDefined())
        m.failHere("'objects.meshes' needs exactly one of 'set' (a file) and 'list' (entries)");
      if (!object_root.empty()) c.meshes.root = object_root;
      c.meshes.root = resolveIn(c.meshes.root, {package_dir, config_dir});
      try {
        if (has_set) {
          c.meshes.objects =
              sim::loadObjectSetFile(resolveIn(set, {package_dir, config_dir}), c.meshes.root);
        } else {
          c.meshes.objects =
              sim::loadObjectSetList(list, "planar dataset config " + path, "objects.meshes.list",
                                     c.meshes.root.empty() ? config_dir : c.meshes.root);
        }
      } catch (const sim::ObjectSetError& e) {
        throw PlanarGenerationError(e.what());
      }
    }
  }
  root.read("gripper", c.gripper);
  root.read("seed", c.seed);
  if (root.has("scenes")) {
    YamlMap s = root.section("scenes");
    PlanarSceneConfig& sc = c.scenes;
    s.read("per_object", sc.per_object);
    s.read("workspace_size", sc.workspace_size);
    s.read("camera_height", sc.camera_height);
    s.read("camera_width", sc.camera.width);
    s.read("camera_height_px", sc.camera.height);
    double focal = sc.camera.fx;
    s.read("focal", focal);
    sc.camera.fx = sc.camera.fy = focal;
    sc.camera.cx = sc.camera.width / 2.0;
    sc.camera.cy = sc.camera.height / 2.0;
    s.read("crop", sc.crop);
    s.read("image_size", sc.image_size);
    if (s.has("noise")) {
      YamlMap n = s.section("noise");
      n.read("model", sc.noise_model);
      n.read("fraction", sc.noise_fraction);
    }
    if (sc.per_object < 1) s.fail("per_object", "must be >= 1");
    if (!(sc.workspace_size > 0.0)) s.fail("workspace_size", "must be > 0");
    if (!(sc.camera_height > 0.1)) s.fail("camera_height", "must be > 0.1 m");
    if (sc.crop < 16) s.fail("crop", "must be >= 16 px");
    if (sc.image_size < 16) s.fail("image_size", "must be >= 16 px");
    if (!(sc.noise_fraction >= 0.0 && sc.noise_fraction <= 1.0))
      s.fail("noise", "fraction must be in [0, 1]");
    try {
      sim::parseDepthNoiseModel(sc.noise_model);
      sc.camera.validate();
    } catch (const std::invalid_argument& e) {
      s.failHere(e.what());
    }
  }
  if (root.has("labels")) {
    YamlMap l = root.section("labels");
    PlanarLabelConfig& lc = c.labels;
    l.read("protocol", lc.protocol_file);
    l.read("stride", lc.stride);
    l.read("angles", lc.angles);
    l.read("clearance", lc.clearance);
    l.read("min_opening", lc.min_opening);
    l.read("max_trials", lc.max_trials);
    l.read("max_collision_labels", lc.max_collision_labels);
    l.read("max_candidates_factor", lc.max_candidates_factor);
    l.read("min_centres", lc.min_centres);
    l.read("max_normal_angle_deg", lc.max_normal_angle_deg);
    l.read("extra_openings", lc.extra_openings);
    l.read("grasp_depth", lc.trial.height.grasp_depth);
    l.read("min_tcp_height", lc.trial.height.min_tcp_height);
    l.read("depth_window", lc.trial.height.window);
    l.read("correct_depth_scale", lc.trial.height.correct_depth_scale);
    l.read("approach_distance", lc.trial.approach_distance);
    l.read("approach_step", lc.trial.approach_step);
    l.read("physics", lc.trial.physics);
    if (lc.stride < 1) l.fail("stride", "must be >= 1");
    if (lc.angles < 1) l.fail("angles", "must be >= 1");
    if (lc.max_trials < 0) l.fail("max_trials", "must be >= 0");
    if (lc.max_collision_labels < 0) l.fail("max_collision_labels", "must be >= 0");
    if (lc.max_candidates_factor < 1) l.fail("max_candidates_factor", "must be >= 1");
    if (lc.extra_openings < 0) l.fail("extra_openings", "must be >= 0");
    if (!(lc.clearance >= 0.0)) l.fail("clearance", "must be >= 0");
    if (lc.trial.height.window < 1) l.fail("depth_window", "must be >= 1");
    lc.protocol_file = resolveIn(lc.protocol_file, {package_dir, config_dir});
  }
  root.finish();
  return c;
}

// ---- generator ----------------------------------------------------------------------------------

PlanarDatasetGenerator::PlanarDatasetGenerator(PlanarDatasetConfig config, std::string out_dir,
                                               std::string package_dir)
    : config_(std::move(config)),
      out_dir_(std::move(out_dir)),
      package_dir_(std::move(package_dir)),
      gripper_([&] {
        try {
          return core::GripperModel::load(config_.gripper, package_dir_ + "/urdf");
        } catch (const core::GripperModelError& e) {
          throw PlanarGenerationError(std::string("gripper: ") + e.what());
        }
      }()),
      protocol_([&] {
        try {
          return config_.labels.protocol_file.empty()
                     ? PlanarTrialRunner::loadProtocol(package_dir_)
                     : sim::TrialProtocol::fromYaml(config_.labels.protocol_file);
        } catch (const sim::TrialProtocolError& e) {
          throw PlanarGenerationError(std::string("labels.protocol: ") + e.what());
        }
      }()) {
  // The dataset's own copy of its decompositions, as generate_dataset's (docs/simulation.md):
  // evaluate_planar's trials use the very pieces the labels were made with.
  if (protocol_.shapes.dataset_cache_dir.empty()) {
    protocol_.shapes.dataset_cache_dir = (fs::path(out_dir_) / "cache" / "shapes").string();
  }
  std::error_code ec;
  fs::create_directories(fs::path(out_dir_) / "meshes", ec);
  fs::create_directories(fs::path(out_dir_) / "scenes", ec);
  if (ec) throw PlanarGenerationError("cannot create '" + out_dir_ + "': " + ec.message());
}

std::string PlanarDatasetGenerator::sceneFile(const std::string& name) const {
  return (fs::path(out_dir_) / "scenes" / (name + ".h5")).string();
}

std::string PlanarDatasetGenerator::meshFile(const std::string& name) const {
  return (fs::path(out_dir_) / "meshes" / (name + ".obj")).string();
}

std::vector<PlanarObjectJob> PlanarDatasetGenerator::jobs() const {
  std::vector<PlanarObjectJob> out;
  const data::ObjectLibraryConfig objects = config_.objects;
  // The library's objects are labelled with the 6-DoF dataset's density and friction.
  const sim::ObjectSetDefaults defaults;
  for (const data::ObjectDescriptor& d : data::listObjects(objects)) {
    PlanarObjectJob job;
    job.name = d.name;
    job.family = d.family;
    job.split = d.split;
    job.library_seed = d.seed;
    job.build_mesh = [d, objects] { return data::buildObjectMesh(d, objects); };
    job.density = defaults.density;
    job.friction = defaults.friction;
    out.push_back(std::move(job));
  }
  for (const sim::ObjectSpec& spec : config_.meshes.objects) {
    PlanarObjectJob job;
    job.name = spec.type;
    job.family = "mesh";
    job.split = data::splitOf(job.name, objects.val_fraction, objects.test_fraction);
    const std::shared_ptr<const core::Mesh> mesh = spec.mesh;
    job.build_mesh = [mesh] { return *mesh; };
    job.density = spec.density;
    job.friction = spec.friction;
    job.resting = spec.resting;
    out.push_back(std::move(job));
  }
  return out;
}

std::vector<PlanarGrasp> PlanarDatasetGenerator::candidates(const cv::Mat& depth,
                                                            const cv::Mat& mask,
                                                            const PlanarView& view, int max,
                                                            std::size_t* generated) const {
  const PlanarLabelConfig& lc = config_.labels;
  const GraspHeightRule& rule = lc.trial.height;
  const int h = mask.rows, w = mask.cols;
  const auto inMask = [&](double u, double v) {
    const int c = static_cast<int>(std::lround(u)), r = static_cast<int>(std::lround(v));
    return c >= 0 && r >= 0 && c < w && r < h && mask.at<std::uint8_t>(r, c) != 0;
  };
  // Distance along (dx, dy) from (u, v) to the mask's edge (half-pixel steps).
  const auto reach = [&](double u, double v, double dx, double dy) {
    double t = 0.0;
    const double limit = static_cast<double>(w + h);
    while (t < limit && inMask(u + (t + 0.5) * dx, v + (t + 0.5) * dy)) t += 0.5;
    return t;
  };
  // Finger geometry: how far below the TCP the fingertips reach, how thick a pad is.
  const auto pads = gripper_.fingerPadBoxes(gripper_.maxOpening());
  double tip_below_tcp = 0.0, pad_thickness = 0.0, pad_size = 0.0;
  for (const auto& pad : pads) {
    const double bottom =
        pad.pose.translation().z() + pad.halfExtentAlong(Eigen::Vector3d::UnitZ());
    tip_below_tcp = std::max(tip_below_tcp, bottom - gripper_.tcpDepth());
    pad_thickness = std::max(pad_thickness, 2.0 * pad.halfExtentAlong(Eigen::Vector3d::UnitX()));
    pad_size = std::max(pad_size, 2.0 * pad.halfExtentAlong(Eigen::Vector3d::UnitY()));
  }
  const double scale = rule.correct_depth_scale ? depthScale(depth, view) : 1.0;
  const auto surfaceZ = [&](int c, int r) {
    const float d = depth.at<float>(r, c);
    if (!std::isfinite(d) || d <= 0.0f) return -1e9;  // no depth: treat as free
    return view.pixelToWorld(c, r, d / scale).z();
  };

  // A small object gets a finer grid, so that it has enough centres.
  const double area = cv::countNonZero(mask);
  const int stride =
      std::clamp(static_cast<int>(std::floor(std::sqrt(area / std::max(1, lc.min_centres)))), 2,
                 std::max(2, lc.stride));
  // The silhouette's outward normals (the smoothed mask's downhill gradient): the chord's ends
  // must meet the outline nearly square to the closing axis (antipodal in the image), or the
  // fingers squeeze the object out sideways (a sphere grasped off its middle).
  cv::Mat soft, gx, gy;
  mask.convertTo(soft, CV_32F);
  cv::GaussianBlur(soft, soft, cv::Size(7, 7), 2.0);
  cv::Sobel(soft, gx, CV_32F, 1, 0, 3);
  cv::Sobel(soft, gy, CV_32F, 0, 1, 3);
  const double min_cos = std::cos(lc.max_normal_angle_deg * kPi / 180.0);
  // cos of the angle between the outward normal at (u, v) and (dx, dy); -1 where flat.
  const auto normalCos = [&](double u, double v, double dx, double dy) {
    const int c = std::clamp(static_cast<int>(std::lround(u)), 0, w - 1);
    const int r = std::clamp(static_cast<int>(std::lround(v)), 0, h - 1);
    const double nx = -gx.at<float>(r, c), ny = -gy.at<float>(r, c);
    const double n = std::hypot(nx, ny);
    return n > 1e-6 ? (nx * dx + ny * dy) / n : -1.0;
  };
  std::vector<Candidate> all;
  std::size_t count = 0;
  const int first = stride / 2;
  for (int r = first; r < h; r += stride) {
    for (int c = first; c < w; c += stride) {
      if (mask.at<std::uint8_t>(r, c) == 0) continue;
      for (int k = 0; k < lc.angles; ++k) {
        ++count;
        const double angle = -kPi / 2.0 + kPi * k / lc.angles;
        const double dx = std::cos(angle), dy = std::sin(angle);
        const double tp = reach(c, r, dx, dy), tm = reach(c, r, -dx, -dy);
        const double chord = tp + tm;
        const double cos_p = normalCos(c + tp * dx, r + tp * dy, dx, dy);
        const double cos_m = normalCos(c - tm * dx, r - tm * dy, -dx, -dy);
        if (cos_p < min_cos || cos_m < min_cos) continue;
        // The rectangle sits centred on the chord through the centre.
        const double u = c + 0.5 * (tp - tm) * dx, v = r + 0.5 * (tp - tm) * dy;
        const double tcp_z = graspTcpHeight(depth, u, v, view, rule, scale);
        if (!std::isfinite(tcp_z)) continue;
        const auto tcp = view.pixelOnPlane(u, v, tcp_z);
        if (!tcp) continue;
        const double dist = view.depthOf(*tcp);
        const double chord_m = pixelsToMetres(view, chord, dist);
        // A chord close to the maximum opening keeps a quarter of the clearance.
        if (chord_m + 0.5 * lc.clearance > gripper_.maxOpening()) continue;
        const double opening =
            std::clamp(chord_m + 2.0 * lc.clearance, lc.min_opening, gripper_.maxOpening());
        const double width_px = metresToPixels(view, opening, dist);
        const double jaw_px = metresToPixels(view, pad_size, dist);
        const double thick_px = std::max(1.0, metresToPixels(view, pad_thickness, dist));
        // Both jaws must come down beside the object: every pixel under a pad's footprint is
        // lower than the fingertips (or not the object).
        const double tip_z = tcp_z - tip_below_tcp;
        bool free = true;
        for (int side = -1; side <= 1 && free; side += 2) {
          for (double a = 0.5 * width_px; a <= 0.5 * width_px + thick_px && free; a += 1.0) {
            for (double b = -0.5 * jaw_px; b <= 0.5 * jaw_px && free; b += 1.0) {
              const double pu = u + side * a * dx - b * dy, pv = v + side * a * dy + b * dx;
              const int pc = static_cast<int>(std::lround(pu)),
                        pr = static_cast<int>(std::lround(pv));
              if (pc < 0 || pr < 0 || pc >= w || pr >= h) continue;
              if (surfaceZ(pc, pr) > tip_z + 0.002) free = false;
            }
          }
        }
        if (!free) continue;
        // Rank: a chord short against the perpendicular one (across the narrow side), centred
        // on the object's extent across the closing axis.
        const double qp = reach(u, v, -dy, dx), qm = reach(u, v, dy, -dx);
        const double across = qp + qm;
        Candidate cand;
        cand.grasp.x = u;
        cand.grasp.y = v;
        cand.grasp.angle = canonicalAngle(angle);
        cand.grasp.width = width_px;
        cand.grasp.jaw = jaw_px;
        cand.grasp.score = 1.0;
        const double off_centre = std::abs(qp - qm) / std::max(1.0, across);
        cand.score = chord / std::max(1.0, across) + 0.5 * off_centre + (2.0 - cos_p - cos_m);
        cand.cell = static_cast<long long>(r) * w + c;
        all.push_back(cand);
        for (int e = 1; e <= lc.extra_openings; ++e) {
          Candidate wide = cand;
          const double o = opening + (gripper_.maxOpening() - opening) * e /
                                         static_cast<double>(lc.extra_openings);
          wide.grasp.width = metresToPixels(view, o, dist);
          wide.score += 0.25 * e;
          all.push_back(wide);
        }
      }
    }
  }
  if (generated) *generated = count;
  // Best first; then round-robin over centres so the trials cover the whole object.
  std::stable_sort(all.begin(), all.end(),
                   [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
  std::map<long long, int> taken;
  std::vector<PlanarGrasp> out;
  const std::size_t limit = max < 0 ? all.size() : static_cast<std::size_t>(max);
  std::vector<bool> used(all.size(), false);
  for (int round = 0; out.size() < limit; ++round) {
    bool any = false;
    for (std::size_t i = 0; i < all.size() && out.size() < limit; ++i) {
      if (used[i]) continue;
      int& n = taken[all[i].cell];
      if (n > round) continue;
      ++n;
      used[i] = true;
      any = true;
      out.push_back(all[i].grasp);
    }
    if (!any) break;
  }
  return out;
}

PlanarObjectResult PlanarDatasetGenerator::processObject(const PlanarObjectJob& job) const {
  PlanarObjectResult result;
  PlanarManifestEntry& entry = result.entry;
  entry.name = job.name;
  entry.family = job.family;
  entry.split = job.split;
  entry.seed = job.library_seed;
  entry.file = "scenes/" + job.name + ".h5";
  entry.mesh_file = "meshes/" + job.name + ".obj";
  const PlanarSceneConfig& sc = config_.scenes;
  const std::uint64_t seed = data::seedFromName(job.name, config_.seed);
  data::Random rng(data::subSeed(seed, kSceneStream));

  double t = threadSeconds();
  // Labelled with the mesh as stored (OBJ text rounds the vertices), so that a trial rebuilt
  // from the dataset (SGT, evaluate_planar) reproduces the labels exactly.
  saveMeshAtomically(job.build_mesh(), meshFile(job.name));
  const core::Mesh mesh = core::Mesh::load(meshFile(job.name));
  std::vector<sim::RestingPose> poses;
  int upright = -1;
  try {
    const sim::RestingAnalysis analysis = sim::restingPoses(mesh);
    poses = analysis.poses;
    upright = analysis.upright;
  } catch (const std::exception&) {
    // A flat or degenerate hull: the bottom-centre frame stands in for a resting pose.
  }
  PlanarTrialRunner runner(gripper_, protocol_, config_.labels.trial);
  result.times.mesh = threadSeconds() - t;

  PlanarObjectData out;
  out.object = job.name;
  out.family = job.family;
  out.split = job.split;
  out.mesh_file = entry.mesh_file;
  out.density = job.density;
  out.friction = job.friction;
  out.table_z = 0.0;
  out.gripper = gripper_.name();
  const sim::DepthNoiseModel noise_model = sim::parseDepthNoiseModel(sc.noise_model);
  const double s = sc.workspace_size;
  const PlanarView camera_view{
      sc.camera, topDownCameraFromWorld(Eigen::Vector3d(0.5 * s, 0.5 * s, 0.0), sc.camera_height),
      0.0};
  const sim::SceneMesh table = sim::makePlane(0);

  for (int k = 0; k < sc.per_object; ++k) {
    t = threadSeconds();
    // Resting pose by its probability (or upright where the job says so), place and yaw.
    Eigen::Isometry3d rest = uprightPose(mesh);
    const double pick = rng.uniform();
    const bool use_upright = job.resting == sim::RestingMode::kUpright ||
                             (job.resting == sim::RestingMode::kAuto && upright >= 0);
    if (use_upright && upright >= 0) {
      rest = poses[static_cast<std::size_t>(upright)].pose;
    } else if (!use_upright && !poses.empty()) {
      double acc = 0.0;
      std::size_t chosen = poses.size() - 1;
      for (std::size_t i = 0; i < poses.size(); ++i) {
        acc += poses[i].probability;
        if (pick < acc) {
          chosen = i;
          break;
        }
      }
      rest = poses[chosen].pose;
    }
    const core::Mesh resting = mesh.transformed(rest);
    double radius_xy = 0.0;
    for (Eigen::Index i = 0; i < resting.vertices().cols(); ++i) {
      radius_xy = std::max(radius_xy, resting.vertices().col(i).head<2>().norm());
    }
    const double lo = std::min(radius_xy, 0.5 * s), hi = std::max(s - radius_xy, 0.5 * s);
    Eigen::Isometry3d place = Eigen::Isometry3d::Identity();
    place.translation() = Eigen::Vector3d(rng.uniform(lo, hi), rng.uniform(lo, hi), 0.0);
    place.linear() =
        Eigen::AngleAxisd(rng.uniform(0.0, 2.0 * kPi), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const bool noisy =
        noise_model != sim::DepthNoiseModel::kNone && rng.uniform() < sc.noise_fraction;
    const std::uint64_t noise_seed = rng.next();
    PlanarObjectData::Scene scene;
    scene.world_from_object = place * rest;
    scene.noisy = noisy;

    // Crop around the object's centre: rendering the crop's intrinsics directly samples the
    // same pixel centres as rendering the full image and cropping it.
    const core::Mesh placed = mesh.transformed(scene.world_from_object);
    const Eigen::Vector2d centre = camera_view.worldToPixel(placed.boundingBox().center());
    const int x0 = static_cast<int>(std::lround(centre.x() - 0.5 * sc.crop));
    const int y0 = static_cast<int>(std::lround(centre.y() - 0.5 * sc.crop));
    PlanarView crop_view = camera_view.cropped(x0, y0, sc.crop, sc.crop, sc.crop, sc.crop);
    sim::DepthRenderer renderer(crop_view.intrinsics);
    std::vector<sim::SceneMesh> meshes{
        table, sim::SceneMesh{1, scene.world_from_object, mesh.vertices(), mesh.triangles()}};
    cv::Mat depth, ids;
    renderer.render(meshes, crop_view.camera_from_world, depth, &ids);
    const cv::Mat object_pixels = (ids == 1) / 255;  // CV_8U, 0 / 1
    cv::Mat mask_f;
    object_pixels.convertTo(mask_f, CV_32F);
    if (sc.image_size != sc.crop) {
      cv::resize(depth, depth, cv::Size(sc.image_size, sc.image_size), 0, 0, cv::INTER_AREA);
      cv::resize(mask_f, mask_f, cv::Size(sc.image_size, sc.image_size), 0, 0, cv::INTER_AREA);
    }
    mask_f.convertTo(scene.mask, CV_8U, 1.0, 0.0);  // rounds: >= 0.5 covered -> 1
    scene.view = crop_view.cropped(0, 0, sc.crop, sc.crop, sc.image_size, sc.image_size);
    if (noisy) {
      sim::DepthNoise noise(noise_model, noise_seed);
      noise.apply(depth);
    }
    scene.depth = depth;
    result.times.render += threadSeconds() - t;

    t = threadSeconds();
    std::size_t generated = 0;
    const PlanarLabelConfig& lc = config_.labels;
    const std::vector<PlanarGrasp> ranked = candidates(
        scene.depth, scene.mask, scene.view, lc.max_trials * lc.max_candidates_factor, &generated);
    result.candidates += generated;
    result.times.candidates += threadSeconds() - t;
    t = threadSeconds();
    runner.setScene(mesh, scene.world_from_object, job.density, job.friction, out.table_z);
    result.times.mesh += threadSeconds() - t;

    int simulated = 0, collisions = 0;
    for (const PlanarGrasp& g : ranked) {
      if (simulated >= lc.max_trials) break;
      t = threadSeconds();
      const PlanarTrialResult r = runner.run(g, scene.depth, scene.view);
      (r.simulated ? result.times.trials : result.times.prefilter) += threadSeconds() - t;
      simulated += r.simulated ? 1 : 0;
      if (!r.simulated && r.outcome == PlanarOutcome::kCollision &&
          ++collisions > lc.max_collision_labels) {
        continue;  // enough approach collisions stored for this image
      }
      PlanarLabel label;
      label.grasp = g;
      label.grasp.score = r.success() ? 1.0 : 0.0;
      label.outcome = r.outcome;
      label.tcp_z = r.top_down.tcp.z();
      label.opening = r.top_down.grasp.width;
      scene.labels.push_back(label);
      ++result.tried;
      ++result.outcomes[static_cast<std::size_t>(outcomeCode(r.outcome))];
      result.simulated += r.simulated ? 1 : 0;
      entry.num_successes += r.success() ? 1 : 0;
    }
    entry.num_trials += static_cast<int>(scene.labels.size());
    out.scenes.push_back(std::move(scene));
  }
  entry.num_scenes = static_cast<int>(out.scenes.size());

  t = threadSeconds();
  writePlanarObject(sceneFile(job.name), out);
  result.times.writing = threadSeconds() - t;
  return result;
}

std::optional<PlanarObjectResult> PlanarDatasetGenerator::finishedObject(
    const PlanarObjectJob& job) const {
  std::error_code ec;
  if (!fs::exists(sceneFile(job.name), ec) || !fs::exists(meshFile(job.name), ec))
    return std::nullopt;
  try {
    const PlanarObjectData d = readPlanarObject(sceneFile(job.name));
    PlanarObjectResult r;
    r.skipped = true;
    PlanarManifestEntry& e = r.entry;
    e.name = job.name;
    e.family = job.family;
    e.split = job.split;
    e.seed = job.library_seed;
    e.file = "scenes/" + job.name + ".h5";
    e.mesh_file = "meshes/" + job.name + ".obj";
    e.num_scenes = static_cast<int>(d.scenes.size());
    for (const auto& s : d.scenes) {
      e.num_trials += static_cast<int>(s.labels.size());
      for (const auto& l : s.labels) e.num_successes += l.outcome == PlanarOutcome::kSuccess;
    }
    return r;
  } catch (const PlanarDatasetError&) {
    return std::nullopt;  // incomplete or damaged: redo it
  }
}

PlanarRunSummary PlanarDatasetGenerator::run(const std::vector<PlanarObjectJob>& jobs,
                                             const PlanarRunOptions& options) {
  PlanarRunSummary summary;
  const auto start = Clock::now();
  data::ResumableRunOptions run{"generate_planar_dataset",
                                "planar dataset",
                                out_dir_,
                                config_.yaml_text,
                                data::jobNames(jobs, options.limit),
                                options.jobs,
                                options.log ? options.log : &std::cerr};
  summary.objects = run.names.size();
  PlanarManifest manifest;
  manifest.gripper = gripper_.name();
  manifest.image_width = manifest.image_height = config_.scenes.image_size;
  manifest.config_yaml = config_.yaml_text;
  auto steps = data::generatorSteps<PlanarDatasetError>(*this, jobs, manifest, out_dir_);
  steps.has_file = [&](const PlanarManifestEntry& e) {
    return fs::exists(fs::path(out_dir_) / e.file);
  };
  steps.record = [&](const PlanarObjectResult& r) {
    summary.images += static_cast<std::size_t>(r.entry.num_scenes);
    summary.successes += static_cast<std::size_t>(r.entry.num_successes);
    summary.labels += static_cast<std::size_t>(r.entry.num_trials);
    summary.simulated += r.simulated;
    summary.candidates += r.candidates;
    summary.times += r.times;
    for (std::size_t o = 0; o < summary.outcomes.size(); ++o) summary.outcomes[o] += r.outcomes[o];
  };
  steps.progress_suffix = [&](double seconds) {
    std::ostringstream suffix;
    suffix << std::fixed << std::setprecision(1) << summary.images / std::max(1e-9, seconds / 60.0)
           << " img/min, "
           << (summary.images ? static_cast<double>(summary.successes) / summary.images : 0.0)
           << " succ/img";
    return suffix.str();
  };
  data::ResumableRunResult<PlanarManifestEntry> done = data::runResumable(run, steps);
  summary.generated = done.generated;
  summary.skipped = done.skipped;
  summary.failed = done.failed;
  summary.errors = std::move(done.errors);
  summary.seconds = secondsSince(start);
  return summary;
}

}  // namespace graspldm_ros::planar
