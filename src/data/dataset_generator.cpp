#include "dataset_generator.h"
#include "graspldm_ros/core/yaml_util.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "graspldm_ros/data/resumable_runner.h"
#include "graspldm_ros/perception/depth_to_cloud.h"
#include "graspldm_ros/perception/object_segmentation.h"
#include "graspldm_ros/report/progress.h"
#include "graspldm_ros/sim/depth_noise.h"
#include "graspldm_ros/sim/depth_renderer.h"
#include "graspldm_ros/sim/object_set.h"

namespace graspldm_ros::data {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kPi = 3.14159265358979323846;

// Independent random streams of one object (subSeed indices).
constexpr std::uint64_t kSamplingStream = 1;
constexpr std::uint64_t kViewStream = 2;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// ---- config parsing: every key is known, every error names file, key and line ------------------

using YamlMap = core::yaml::Map<DatasetError>;

/// `[min, max]` into lo, hi when the key is present.
void readRange(YamlMap& node, const char* key, double& lo, double& hi) {
  std::vector<double> v;
  if (!node.read(key, v)) return;
  if (v.size() != 2) node.fail(key, "must be [min, max]");
  if (!(v[0] <= v[1])) node.fail(key, "must have min <= max");
  lo = v[0];
  hi = v[1];
}

std::string resolve(const std::string& path, const std::string& base) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  const fs::path candidate = fs::path(base) / path;
  return fs::exists(candidate) ? candidate.lexically_normal().string() : path;
}

/// `path` against the first of `bases` where it exists; as given when none has it.
std::string resolveIn(const std::string& path, const std::vector<std::string>& bases) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  for (const std::string& base : bases) {
    const fs::path candidate = fs::path(base) / path;
    std::error_code ec;
    if (fs::exists(candidate, ec)) return candidate.lexically_normal().string();
  }
  return path;
}

/// objects.meshes of the config `path`: the set or list loaded, names checked against each
/// other and the library's.
MeshSourceConfig readMeshSource(YamlMap& root, const std::string& path,
                                const std::string& package_dir, const std::string& object_root,
                                const ObjectLibraryConfig& library) {
  MeshSourceConfig out;
  const YAML::Node& top = root.node();
  if (!top.IsMap() || !top["objects"].IsDefined() || !top["objects"].IsMap()) return out;
  const YAML::Node& objects = top["objects"];
  const YAML::Node node = objects["meshes"];
  if (!node.IsDefined()) return out;
  YamlMap m(node, root.source(), "objects.meshes");
  if (!node.IsMap()) {
    m.failHere("'objects.meshes' must be a map {set: FILE} or {list: [...]}, with root: DIR");
  }
  const std::string config_dir = fs::path(path).parent_path().string();
  std::string set;
  const bool has_set = m.read("set", set);
  const YAML::Node list = m.value("list");
  m.read("root", out.root);
  m.finish();
  if (has_set == list.IsDefined())
    m.failHere("'objects.meshes' needs exactly one of 'set' (a file) and 'list' (entries)");
  if (!object_root.empty()) out.root = object_root;
  out.root = resolveIn(out.root, {package_dir, config_dir});
  // Entries without a density or friction are labelled as the library's objects are.
  const evaluator::EvaluatorConfig labels;
  const sim::ObjectSetDefaults defaults{labels.density, labels.friction};
  try {
    if (has_set) {
      if (set.empty()) m.fail("set", "must not be empty");
      out.set_file = resolveIn(set, {package_dir, config_dir});
      out.objects = sim::loadObjectSetFile(out.set_file, out.root, defaults);
    } else {
      out.objects = sim::loadObjectSetList(list, "dataset config " + path, "objects.meshes.list",
                                           out.root.empty() ? config_dir : out.root, defaults);
    }
  } catch (const sim::ObjectSetError& e) {
    throw DatasetError(e.what());
  }
  // Names become file names (meshes/<name>.obj, grasps/<name>.h5) and the split's hash key.
  std::set<std::string> names;
  for (const ObjectDescriptor& d : listObjects(library)) names.insert(d.name);
  for (const sim::ObjectSpec& spec : out.objects) {
    const std::string& name = spec.type;
    if (name.empty() || name == "." || name == ".." ||
        name.find_first_of("/\\") != std::string::npos) {
      m.failHere("'objects.meshes': '" + name + "' is not a plain file name (set 'name:')");
    }
    if (!names.insert(name).second) {
      m.failHere("'objects.meshes': the name '" + name +
                 "' is used twice (library objects included); give one a 'name:'");
    }
  }
  return out;
}

// ---- files ------------------------------------------------------------------------------------

void saveMeshAtomically(const core::Mesh& mesh, const std::string& path) {
  const std::string tmp = path + ".tmp";
  mesh.save(tmp);
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw DatasetError("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
}

QualityColumn column(std::size_t n, bool integer) {
  QualityColumn c;
  c.values.assign(n, 0.0);
  c.is_integer = integer;
  return c;
}

/// Keeps the first n grasps (and their quality values) of a file.
void truncate(AcronymGrasps& g, std::size_t n) {
  if (g.transforms.size() <= n) return;
  g.transforms.resize(n);
  for (auto& [group, columns] : g.qualities) {
    for (auto& [name, c] : columns) c.values.resize(n);
  }
}

}  // namespace

// ---- config -------------------------------------------------------------------------------------

void ViewConfig::validate() const {
  const auto bad = [](const std::string& what) { throw DatasetError("views: " + what); };
  if (count < 0) bad("count must be >= 0");
  if (!(radius_min > 0.0) || !(radius_max >= radius_min)) bad("radius must satisfy 0 < min <= max");
  if (!(polar_min_deg >= 0.0) || !(polar_max_deg <= 90.0) || !(polar_min_deg <= polar_max_deg)) {
    bad("polar_deg must lie in [0, 90] with min <= max");
  }
  if (!(workspace_size > 0.0)) bad("workspace_size must be > 0");
  if (!(noise_fraction >= 0.0 && noise_fraction <= 1.0)) bad("noise.fraction must be in [0, 1]");
  try {
    sim::parseDepthNoiseModel(noise_model);
    intrinsics.validate();
  } catch (const std::invalid_argument& e) {
    bad(e.what());
  }
  if (max_tries < 1) bad("max_tries must be >= 1");
  if (min_points < 0) bad("min_points must be >= 0");
}

DatasetConfig DatasetConfig::fromYamlFile(const std::string& path, const std::string& package_dir,
                                          const std::string& object_root) {
  DatasetConfig c;
  {
    std::ifstream in(path);
    if (!in)
      throw DatasetError("dataset config " + path +
                         ": cannot read the file (missing or unreadable)");
    std::ostringstream text;
    text << in.rdbuf();
    c.yaml_text = text.str();
  }
  YamlMap root = YamlMap::loadString(c.yaml_text, "dataset config", path);
  try {
    c.objects = ObjectLibraryConfig::fromYamlFile(path);
  } catch (const ObjectLibraryError& e) {
    throw DatasetError(e.what());
  }
  root.value("objects");  // read above, but for its meshes
  c.meshes = readMeshSource(root, path, package_dir, object_root, c.objects);

  // gripper: a name / URDF path, or {name:, urdf:}.
  c.gripper = c.objects.gripper;
  if (const YAML::Node g = root.value("gripper")) {
    if (g.IsScalar()) {
      root.read("gripper", c.gripper);
    } else {
      YamlMap gm = root.section("gripper");
      gm.read("name", c.gripper);
      std::string urdf;
      gm.read("urdf", urdf);
      if (!urdf.empty()) c.gripper = resolve(urdf, package_dir);
    }
  }

  if (root.has("sampling")) {
    YamlMap s = root.section("sampling");
    SamplerConfig& sc = c.sampling;
    s.read("grasps_per_object", sc.num_grasps);
    s.read("negative_fraction", sc.negative_fraction);
    s.read("friction", sc.friction);
    s.read("seed", c.seed);
    s.read("sample_cone_angle", sc.sample_cone_angle);
    s.read("width_margin", sc.width_margin);
    s.read("min_width", sc.min_width);
    s.read("max_depth_offset", sc.max_depth_offset);
    s.read("max_colliding_fraction", sc.max_colliding_fraction);
    s.read("negative_offset_sigma", sc.negative_offset_sigma);
    s.read("max_attempts_per_grasp", sc.max_attempts_per_grasp);
    s.read("refine_closing", sc.refine_closing);
    s.finish();
    try {
      sc.validate();
    } catch (const std::invalid_argument& e) {
      s.failHere(std::string("sampling: ") + e.what());
    }
  }

  if (root.has("labelling")) {
    YamlMap l = root.section("labelling");
    l.read("physics", c.labelling.physics);
    l.read("protocol", c.labelling.protocol_file);
    l.read("with_table", c.labelling.with_table);
    c.labelling.protocol_file = resolve(c.labelling.protocol_file, package_dir);
  }

  if (root.has("views")) {
    YamlMap v = root.section("views");
    ViewConfig& vc = c.views;
    v.read("count", vc.count);
    readRange(v, "radius", vc.radius_min, vc.radius_max);
    readRange(v, "polar_deg", vc.polar_min_deg, vc.polar_max_deg);
    v.read("workspace_size", vc.workspace_size);
    v.read("min_points", vc.min_points);
    v.read("max_tries", vc.max_tries);
    v.read("correct_depth_scale", vc.correct_depth_scale);
    v.read("width", vc.intrinsics.width);
    v.read("height", vc.intrinsics.height);
    double focal = vc.intrinsics.fx;
    v.read("focal", focal);
    vc.intrinsics.fx = vc.intrinsics.fy = focal;
    vc.intrinsics.cx = vc.intrinsics.width / 2.0;
    vc.intrinsics.cy = vc.intrinsics.height / 2.0;
    if (v.has("noise")) {
      YamlMap n = v.section("noise");
      n.read("model", vc.noise_model);
      n.read("fraction", vc.noise_fraction);
    }
    v.finish();
    try {
      vc.validate();
    } catch (const DatasetError& e) {
      v.failHere(e.what());
    }
  }
  root.finish();
  return c;
}

// ---- generator
// ------------------------------------------------------------------------------------

Eigen::Isometry3d restingPose(const core::Mesh& mesh) {
  const Eigen::AlignedBox3d box = mesh.boundingBox();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(-box.center().x(), -box.center().y(), -box.min().z());
  return t;
}

DatasetGenerator::DatasetGenerator(DatasetConfig config, std::string out_dir,
                                   std::string package_dir)
    : config_(std::move(config)),
      out_dir_(std::move(out_dir)),
      package_dir_(std::move(package_dir)),
      gripper_([&] {
        try {
          return core::GripperModel::load(config_.gripper, package_dir_ + "/urdf");
        } catch (const core::GripperModelError& e) {
          throw DatasetError(std::string("gripper: ") + e.what());
        }
      }()),
      protocol_([&] {
        try {
          return config_.labelling.protocol_file.empty()
                     ? sim::TrialProtocol::defaults()
                     : sim::TrialProtocol::fromYaml(config_.labelling.protocol_file);
        } catch (const sim::TrialProtocolError& e) {
          throw DatasetError(std::string("labelling.protocol: ") + e.what());
        }
      }()),
      sampler_(gripper_, config_.sampling) {
  config_.views.validate();
  // The dataset keeps its own copy of the decompositions its labels were made with (beside the
  // shared cache, which saves the work): a resumed run and later re-labelling find the very same
  // pieces even after the shared cache is cleared or filled by another HACD build.
  if (protocol_.shapes.dataset_cache_dir.empty()) {
    protocol_.shapes.dataset_cache_dir = (fs::path(out_dir_) / "cache" / "shapes").string();
  }
  std::error_code ec;
  fs::create_directories(fs::path(out_dir_) / "meshes", ec);
  fs::create_directories(fs::path(out_dir_) / "grasps", ec);
  if (ec) throw DatasetError("cannot create '" + out_dir_ + "': " + ec.message());
}

std::string DatasetGenerator::graspFile(const std::string& name) const {
  return (fs::path(out_dir_) / "grasps" / (name + ".h5")).string();
}

std::string DatasetGenerator::meshFile(const std::string& name) const {
  return (fs::path(out_dir_) / "meshes" / (name + ".obj")).string();
}

std::vector<ObjectJob> DatasetGenerator::libraryJobs(int limit) const {
  std::vector<ObjectJob> jobs;
  for (const ObjectDescriptor& d : listObjects(config_.objects)) {
    if (limit >= 0 && static_cast<int>(jobs.size()) >= limit) break;
    ObjectJob job;
    job.name = d.name;
    job.family = d.family;
    job.split = d.split;
    job.library_seed = d.seed;
    const ObjectLibraryConfig objects = config_.objects;
    job.build_mesh = [d, objects] { return buildObjectMesh(d, objects); };
    jobs.push_back(std::move(job));
  }
  return jobs;
}

std::vector<ObjectJob> DatasetGenerator::meshJobs() const {
  std::vector<ObjectJob> jobs;
  for (const sim::ObjectSpec& spec : config_.meshes.objects) {
    ObjectJob job;
    job.name = spec.type;
    job.family = "mesh";
    job.split = splitOf(job.name, config_.objects.val_fraction, config_.objects.test_fraction);
    const std::shared_ptr<const core::Mesh> mesh = spec.mesh;
    job.build_mesh = [mesh] { return *mesh; };
    job.density = spec.density;
    job.friction = spec.friction;
    jobs.push_back(std::move(job));
  }
  return jobs;
}

std::vector<ObjectJob> DatasetGenerator::datasetJobs() const {
  std::vector<ObjectJob> jobs = libraryJobs();
  for (ObjectJob& job : meshJobs()) jobs.push_back(std::move(job));
  return jobs;
}

std::vector<ObjectJob> DatasetGenerator::acronymJobs(const std::vector<std::string>& files,
                                                     const std::string& mesh_root,
                                                     int max_grasps) const {
  std::vector<ObjectJob> jobs;
  for (const std::string& file : files) {
    ObjectJob job;
    job.name = fs::path(file).stem().string();
    job.family = "acronym";
    job.split = splitOf(job.name, config_.objects.val_fraction, config_.objects.test_fraction);
    AcronymGrasps grasps;
    {
      std::lock_guard<std::mutex> lock(hdf5Mutex());
      grasps = readAcronym(file);
    }
    if (max_grasps >= 0) truncate(grasps, static_cast<std::size_t>(max_grasps));
    const std::string mesh_path = grasps.object.meshPath(mesh_root);
    const double scale = grasps.object.scale;
    job.build_mesh = [mesh_path, scale] { return core::Mesh::load(mesh_path, scale); };
    job.given = std::move(grasps);
    jobs.push_back(std::move(job));
  }
  return jobs;
}

evaluator::GraspEvaluator DatasetGenerator::makeEvaluator(std::optional<double> density,
                                                          std::optional<double> friction) const {
  evaluator::EvaluatorConfig config;
  if (density) config.density = *density;
  if (friction) config.friction = *friction;
  config.protocol = protocol_;
  config.quality.friction = config_.sampling.friction;
  config.threads = 1;  // objects run in parallel instead
  return evaluator::GraspEvaluator(gripper_, config);
}

std::vector<GraspCandidate> DatasetGenerator::sample(const core::Mesh& mesh,
                                                     const quality::ContactFinder& finder,
                                                     std::uint64_t seed,
                                                     SamplerStats* stats) const {
  return sampler_.sample(mesh, finder, seed, stats);
}

std::size_t DatasetGenerator::label(evaluator::GraspEvaluator& evaluator,
                                    const evaluator::ObjectModel& model,
                                    const std::vector<core::Grasp>& grasps, bool with_table,
                                    AcronymGrasps& out) const {
  evaluator::EvaluationRequest request;
  request.with_table = with_table;
  request.run_physics = config_.labelling.physics;
  const std::vector<evaluator::GraspEvaluation> results =
      evaluator.evaluate(model, grasps, request);

  const std::size_t n = grasps.size();
  QualityGroup& bullet = out.qualities[kBulletGroup];
  QualityGroup& analytic = out.qualities[kAnalyticGroup];
  for (const char* name : {kObjectInGripper, "collision_free"}) bullet[name] = column(n, true);
  for (const char* name :
       {"object_motion_during_closing_linear", "object_motion_during_closing_angular",
        "object_motion_during_shaking_linear", "object_motion_during_shaking_angular",
        "final_opening"}) {
    bullet[name] = column(n, false);
  }
  for (const char* name : {"force_closure", "antipodal"}) analytic[name] = column(n, true);
  for (const char* name : {"epsilon", "volume", "distance_to_center", "contact_width"}) {
    analytic[name] = column(n, false);
  }
  const quality::ContactParams& contact = evaluator.config().quality.contact;
  std::size_t trials = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const evaluator::GraspEvaluation& e = results[i];
    trials += e.physics_run ? 1 : 0;
    bullet[kObjectInGripper].values[i] = e.success ? 1.0 : 0.0;
    bullet["collision_free"].values[i] = e.collision_free ? 1.0 : 0.0;
    bullet["object_motion_during_closing_linear"].values[i] = e.motion_closing_linear;
    bullet["object_motion_during_closing_angular"].values[i] = e.motion_closing_angular;
    bullet["object_motion_during_shaking_linear"].values[i] = e.motion_shaking_linear;
    bullet["object_motion_during_shaking_angular"].values[i] = e.motion_shaking_angular;
    analytic["force_closure"].values[i] = e.force_closure ? 1.0 : 0.0;
    analytic["antipodal"].values[i] = e.antipodal ? 1.0 : 0.0;
    analytic["epsilon"].values[i] = e.epsilon;
    analytic["volume"].values[i] = e.volume;
    analytic["distance_to_center"].values[i] = e.distance_to_center;
    // The evaluator reports neither contacts nor the trial's final opening: both come from the
    // same pad contact model it uses (central ray, the gripper's pads), on the rigid object.
    double contact_width = std::numeric_limits<double>::quiet_NaN();
    double final_opening = 0.0;
    if (e.valid) {
      const quality::GraspContacts c =
          model.contacts->findContacts(grasps[i].pose, std::max(grasps[i].width, 1e-4), contact);
      final_opening = c.closed_width;
      if (c.found()) contact_width = c.closed_width;
    }
    analytic["contact_width"].values[i] = contact_width;
    bullet["final_opening"].values[i] = final_opening;
  }
  return trials;
}

std::vector<PartialView> DatasetGenerator::renderViews(const core::Mesh& mesh,
                                                       std::uint64_t seed) const {
  const ViewConfig& vc = config_.views;
  std::vector<PartialView> views;
  if (vc.count == 0) return views;
  Random rng(seed);
  const Eigen::Isometry3d rest = restingPose(mesh);
  const core::Mesh resting = mesh.transformed(rest);
  const Eigen::AlignedBox3d box = resting.boundingBox();
  double radius_xy = 0.0;  // horizontal reach from the resting frame's z axis
  for (Eigen::Index i = 0; i < resting.vertices().cols(); ++i) {
    radius_xy = std::max(radius_xy, resting.vertices().col(i).head<2>().norm());
  }
  const double s = vc.workspace_size;
  const double lo = std::min(radius_xy, 0.5 * s), hi = std::max(s - radius_xy, 0.5 * s);

  sim::DepthRenderer renderer(vc.intrinsics);
  const perception::DepthToCloud to_cloud(vc.intrinsics);
  const sim::DepthNoiseModel noise_model = sim::parseDepthNoiseModel(vc.noise_model);
  std::vector<sim::SceneMesh> scene(2);
  scene[0] = sim::makePlane(0);
  scene[1].id = 1;
  scene[1].vertices = mesh.vertices();
  scene[1].triangles = mesh.triangles();
  cv::Mat depth;
  Eigen::Matrix3Xf cloud;

  for (int k = 0; k < vc.count; ++k) {
    // Placement and noise are drawn once per view, the camera once per try.
    PartialView view;
    Eigen::Isometry3d place = Eigen::Isometry3d::Identity();
    place.translation() = Eigen::Vector3d(rng.uniform(lo, hi), rng.uniform(lo, hi), 0.0);
    place.linear() =
        Eigen::AngleAxisd(rng.uniform(0.0, 2.0 * kPi), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    view.world_from_object = place * rest;
    const bool noisy =
        noise_model != sim::DepthNoiseModel::kNone && rng.uniform() < vc.noise_fraction;
    const std::uint64_t noise_seed = rng.next();
    scene[1].world_from_mesh = view.world_from_object;
    const Eigen::Vector3d centre = place * box.center();

    perception::SegmentationParams seg;
    const double reach = radius_xy + 0.1;  // object plus enough table for the plane fit
    seg.crop_min_x = static_cast<float>(centre.x() - reach);
    seg.crop_max_x = static_cast<float>(centre.x() + reach);
    seg.crop_min_y = static_cast<float>(centre.y() - reach);
    seg.crop_max_y = static_cast<float>(centre.y() + reach);
    seg.crop_max_z = static_cast<float>(box.max().z() + 0.1);
    seg.correct_depth_scale = vc.correct_depth_scale;

    for (int attempt = 0; attempt < vc.max_tries; ++attempt) {
      sim::SphereViewpoint viewpoint;
      viewpoint.centre = centre;
      viewpoint.radius = rng.uniform(vc.radius_min, vc.radius_max);
      viewpoint.polar = rng.uniform(vc.polar_min_deg, vc.polar_max_deg) * kPi / 180.0;
      viewpoint.azimuth = rng.uniform(0.0, 2.0 * kPi);
      const Eigen::Isometry3d camera_from_world = viewpoint.cameraFromWorld();
      view.world_from_camera = camera_from_world.inverse();
      seg.setCameraOrigin(view.world_from_camera.translation().cast<float>());
      renderer.render(scene, camera_from_world, depth);
      if (noisy) {
        sim::DepthNoise noise(noise_model, noise_seed + static_cast<std::uint64_t>(attempt));
        noise.apply(depth);
      }
      const Eigen::Isometry3f world_from_camera = view.world_from_camera.cast<float>();
      to_cloud.convert(depth, cloud, &world_from_camera);
      const perception::SegmentationResult result = perception::segmentObjects(cloud, seg);
      // One object on the table: its cluster is the biggest one.
      const perception::SegmentedObject* best = nullptr;
      for (const auto& o : result.objects) {
        if (!best || o.points.cols() > best->points.cols()) best = &o;
      }
      view.points = best ? best->points : Eigen::Matrix3Xf(3, 0);
      if (view.points.cols() >= vc.min_points) break;
    }
    views.push_back(std::move(view));
  }
  return views;
}

ObjectResult DatasetGenerator::processObject(const ObjectJob& job) const {
  ObjectResult result;
  ManifestEntry& entry = result.entry;
  entry.name = job.name;
  entry.family = job.family;
  entry.seed = job.library_seed;
  entry.split = job.split;
  entry.grasp_file = "grasps/" + job.name + ".h5";
  entry.mesh_file = "meshes/" + job.name + ".obj";
  const std::uint64_t seed = seedFromName(job.name, config_.seed);

  auto t = Clock::now();
  core::Mesh mesh = job.build_mesh();
  if (!job.given) {
    // Library meshes already rest on z = 0; enforce it so the table model is right.
    const Eigen::Isometry3d rest = restingPose(mesh);
    if (rest.translation().norm() > 1e-9) mesh = mesh.transformed(rest);
  }
  saveMeshAtomically(mesh, meshFile(job.name));
  evaluator::GraspEvaluator evaluator = makeEvaluator(job.density, job.friction);
  const auto model = evaluator.addObject(job.name, mesh);
  result.times.mesh = secondsSince(t);

  t = Clock::now();
  AcronymGrasps grasps;
  std::vector<core::Grasp> to_label;
  if (job.given) {
    grasps = *job.given;
    for (const Eigen::Matrix4d& m : grasps.transforms) {
      core::Grasp g;
      g.pose = core::isometryFromMatrix(m);
      g.width = gripper_.maxOpening();
      to_label.push_back(g);
    }
  } else {
    const std::vector<GraspCandidate> candidates =
        sample(mesh, *model->contacts, subSeed(seed, kSamplingStream), &result.sampler);
    for (const GraspCandidate& c : candidates) {
      to_label.push_back(c.grasp);
      grasps.transforms.push_back(c.grasp.pose.matrix());
    }
    grasps.gripper_type = gripper_.name();
    grasps.gripper_configuration = {0.5 * gripper_.maxOpening()};
    const double density = evaluator.config().density;
    const core::MassProperties mp = mesh.massProperties(density);
    grasps.object.density = density;
    grasps.object.friction = evaluator.config().friction;
    grasps.object.mass = mp.mass;
    grasps.object.volume = mp.volume;
    grasps.object.com = mp.com;
    grasps.object.inertia = inertiaToAcronym(mp.inertia);
  }
  // The mesh is stored in metres beside the file.
  grasps.object.file = entry.mesh_file;
  grasps.object.scale = 1.0;
  result.times.sampling = secondsSince(t);

  t = Clock::now();
  const bool with_table = config_.labelling.with_table && !job.given;
  result.physics_trials = label(evaluator, *model, to_label, with_table, grasps);
  result.times.labelling = secondsSince(t);

  t = Clock::now();
  DatasetObject object;
  object.views = renderViews(mesh, subSeed(seed, kViewStream));
  result.times.views = secondsSince(t);

  t = Clock::now();
  entry.num_grasps = static_cast<int>(grasps.size());
  entry.num_successes = static_cast<int>(grasps.successes(kBulletGroup));
  entry.num_views = static_cast<int>(object.views.size());
  object.grasps = std::move(grasps);
  writeDatasetObject(graspFile(job.name), object);
  result.times.writing = secondsSince(t);
  return result;
}

std::optional<ObjectResult> DatasetGenerator::finishedObject(const ObjectJob& job) const {
  const std::string path = graspFile(job.name);
  std::error_code ec;
  if (!fs::exists(path, ec) || !fs::exists(meshFile(job.name), ec)) return std::nullopt;
  try {
    const DatasetObject object = readDatasetObject(path, /*read_views=*/true);
    ObjectResult r;
    r.skipped = true;
    ManifestEntry& e = r.entry;
    e.name = job.name;
    e.family = job.family;
    e.seed = job.library_seed;
    e.split = job.split;
    e.grasp_file = "grasps/" + job.name + ".h5";
    e.mesh_file = "meshes/" + job.name + ".obj";
    e.num_grasps = static_cast<int>(object.grasps.size());
    e.num_successes = static_cast<int>(object.grasps.successes(kBulletGroup));
    e.num_views = static_cast<int>(object.views.size());
    return r;
  } catch (const AcronymError&) {
    return std::nullopt;  // incomplete or damaged: redo it
  }
}

RunSummary DatasetGenerator::run(const std::vector<ObjectJob>& jobs, const RunOptions& options) {
  const auto start = Clock::now();
  RunSummary summary;
  ResumableRunOptions run{"generate_dataset",
                          "dataset",
                          out_dir_,
                          config_.yaml_text,
                          jobNames(jobs, options.limit),
                          options.jobs,
                          options.log ? options.log : &std::cerr};
  summary.objects = run.names.size();
  DatasetManifest manifest;
  manifest.gripper = gripper_.name();
  manifest.config_yaml = config_.yaml_text;
  manifest.trial_protocol_version = protocol_.version;
  // Resuming under another trial protocol would mix two kinds of labels: say so (the runner
  // warns about another config the same way; finished objects are kept).
  if (fs::exists(fs::path(out_dir_) / "manifest.json")) {
    try {
      if (DatasetManifest::read(out_dir_).trial_protocol_version != protocol_.version) {
        (*run.log) << "[generate_dataset] warning: " << out_dir_
                   << " was generated with another trial protocol version; finished objects are"
                   << " kept as they are (use a new --out to regenerate)\n";
      }
    } catch (const AcronymError&) {
      // an unreadable manifest is simply rewritten
    }
  }
  auto steps = generatorSteps<AcronymError>(*this, jobs, manifest, out_dir_);
  steps.has_file = [&](const ManifestEntry& e) {
    return fs::exists(fs::path(out_dir_) / e.grasp_file);
  };
  std::size_t generated_grasps = 0;
  steps.record = [&](const ObjectResult& r) {
    generated_grasps += static_cast<std::size_t>(r.entry.num_grasps);
  };
  steps.progress_suffix = [&](double seconds) {
    std::ostringstream suffix;
    suffix.precision(3);
    suffix << generated_grasps / std::max(1e-9, seconds) << " grasps/s";
    return suffix.str();
  };
  ResumableRunResult<ManifestEntry> done = runResumable(run, steps);
  summary.generated = done.generated;
  summary.skipped = done.skipped;
  summary.failed = done.failed;
  summary.errors = std::move(done.errors);
  for (const auto& e : done.entries) {
    if (!e) continue;
    summary.grasps += static_cast<std::size_t>(e->num_grasps);
    summary.successes += static_cast<std::size_t>(e->num_successes);
  }
  if (options.write_stats) writeStats();
  summary.seconds = secondsSince(start);
  return summary;
}

}  // namespace graspldm_ros::data
