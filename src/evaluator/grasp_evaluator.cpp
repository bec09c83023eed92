#include "graspldm_ros/evaluator/grasp_evaluator.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

namespace graspldm_ros::evaluator {
namespace {

/// Pad geometry of the analytic contact model taken from the gripper's URDF pads, so the Panda
/// and the WidowX are measured with their own fingers.
quality::QualityParams withGripperPads(quality::QualityParams params,
                                       const core::GripperModel& gripper) {
  const auto pads = gripper.fingerPadBoxes(gripper.maxOpening());
  params.contact.tcp_depth = pads[0].pose.translation().z();
  params.contact.pad_size_y = 2.0 * pads[0].halfExtentAlong(Eigen::Vector3d::UnitY());
  params.contact.pad_size_z = 2.0 * pads[0].halfExtentAlong(Eigen::Vector3d::UnitZ());
  return params;
}

std::string cacheKey(const std::string& path, double scale) {
  std::ostringstream key;
  key.precision(17);
  key << path << "@" << scale;
  return key.str();
}

}  // namespace

GraspEvaluator::GraspEvaluator(const core::GripperModel& gripper, EvaluatorConfig config)
    : gripper_(gripper), config_(std::move(config)), collision_(gripper) {
  config_.quality.contact.point_model = quality::ContactPointModel::kGraspAxis;
  config_.quality = withGripperPads(config_.quality, gripper_);
  config_.protocol.validate();
  config_.threads = std::max(1, config_.threads);
}

std::shared_ptr<const ObjectModel> GraspEvaluator::build(const std::string& key,
                                                         core::Mesh mesh) const {
  auto model = std::make_shared<ObjectModel>();
  model->key = key;
  const core::MeshCheck check = mesh.check();
  if (!check.closed) {
    throw core::MeshError("object '" + key + "': " + check.describe() +
                          " — the evaluator needs a closed mesh for mass properties");
  }
  model->mass_properties = mesh.massProperties(1.0);
  model->torque_scale = quality::torqueScale(mesh.vertices(), model->mass_properties.com);
  model->contacts = std::make_shared<quality::ContactFinder>(mesh.vertices(), mesh.triangles());
  model->geometry = sim::objectGeometry(mesh, config_.protocol.shapes);
  // The FCL scene of the mesh alone: the pre-grasp check copies it (cheap, shared BVH) and the
  // trial checks its successes against it.
  model->scene = sim::realMeshScene(mesh);
  // What the model holds on the heap: the mesh arrays, the contact finder's triangles and BVH,
  // the vertices of the collision shapes. Against glibc's heap growth per object on the ACRONYM
  // Mug (2.3k triangles, 39 convex pieces): 0.582 MB measured, this sum 0.579 MB.
  const std::size_t mesh_bytes = static_cast<std::size_t>(mesh.vertices().size()) * sizeof(double) +
                                 static_cast<std::size_t>(mesh.triangles().size()) * sizeof(int);
  std::size_t shape_bytes = 0;
  if (model->geometry) {
    for (const auto& hull : model->geometry->hulls) {
      shape_bytes += static_cast<std::size_t>(hull.size()) * sizeof(double);
    }
    shape_bytes +=
        static_cast<std::size_t>(model->geometry->mesh_vertices.size()) * sizeof(double) +
        static_cast<std::size_t>(model->geometry->mesh_triangles.size()) * sizeof(int);
  }
  // FCL's copy of the mesh and its OBBRSS tree (2n - 1 nodes of ~250 bytes for n triangles).
  const std::size_t fcl_bytes = mesh_bytes + static_cast<std::size_t>(mesh.numTriangles()) * 500;
  model->bytes = mesh_bytes + model->contacts->bytes() + shape_bytes + fcl_bytes + 4096;
  model->mesh = std::move(mesh);
  return model;
}

std::shared_ptr<const ObjectModel> GraspEvaluator::store(const std::string& key,
                                                         std::shared_ptr<const ObjectModel> model,
                                                         bool pinned) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = objects_.find(key); it != objects_.end()) {  // replaced (or loaded twice at once)
    bytes_ -= it->second.model->bytes;
    recency_.erase(it->second.recency);
    objects_.erase(it);
  }
  recency_.push_front(key);
  objects_[key] = Entry{model, pinned, recency_.begin()};
  bytes_ += model->bytes;
  // Evict the least recently used loaded objects until the budget holds (the new one may go
  // too when it alone is over budget: the caller still holds it for this call).
  for (auto it = recency_.end(); bytes_ > config_.cache_bytes && it != recency_.begin();) {
    --it;
    const auto entry = objects_.find(*it);
    if (entry->second.pinned) continue;
    bytes_ -= entry->second.model->bytes;
    objects_.erase(entry);
    it = recency_.erase(it);
  }
  return model;
}

std::size_t GraspEvaluator::cachedObjects() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return objects_.size();
}

std::size_t GraspEvaluator::cachedBytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bytes_;
}

std::shared_ptr<const ObjectModel> GraspEvaluator::loadObject(const std::string& mesh_path,
                                                              double scale) {
  const std::string key = cacheKey(mesh_path, scale);
  if (auto found = findObject(key)) return found;
  return store(key, build(key, core::Mesh::load(mesh_path, scale)), false);
}

std::shared_ptr<const ObjectModel> GraspEvaluator::addObject(const std::string& key,
                                                             const core::Mesh& mesh) {
  return store(key, build(key, mesh), true);
}

std::shared_ptr<const ObjectModel> GraspEvaluator::findObject(const std::string& key) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = objects_.find(key);
  if (it == objects_.end()) return nullptr;
  recency_.splice(recency_.begin(), recency_, it->second.recency);  // now the most recent
  return it->second.model;
}

std::vector<GraspEvaluation> GraspEvaluator::evaluate(const ObjectModel& object,
                                                      const std::vector<core::Grasp>& grasps,
                                                      const EvaluationRequest& request) const {
  const double density = request.density > 0 ? request.density : config_.density;
  const double friction = request.friction > 0 ? request.friction : config_.friction;

  // Everything is computed in the mesh frame; the table (z = 0 of the request frame) moves with
  // it. The physics world is the request frame itself (object placed at object_pose).
  const Eigen::Isometry3d to_object = request.object_pose.inverse();
  // Collision scene: the mesh frame, or with a table the request frame (the table is z ≤ 0 of
  // the scene frame) with the object posed in it.
  quality::CollisionScene scene = *object.scene;
  if (request.with_table) {
    scene.setPose("object", request.object_pose);
    scene.addTable(0.0);
  }
  sim::TrialProtocol protocol = config_.protocol;
  protocol.with_table = request.with_table;
  protocol.table_normal = Eigen::Vector3d::UnitZ();
  protocol.table_offset = 0.0;

  std::vector<GraspEvaluation> results(grasps.size());
  const int threads =
      std::min<int>(config_.threads, std::max<std::size_t>(1, grasps.size() / 4 + 1));

  // One Bullet world per thread, built here so that a bad object throws to the caller.
  std::vector<std::unique_ptr<sim::GraspTrialRunner>> runners(threads);
  if (request.run_physics) {
    for (auto& runner : runners) {
      runner = std::make_unique<sim::GraspTrialRunner>(gripper_, protocol);
      runner->setObject(object.geometry, density, friction, request.object_pose, object.scene);
    }
  }

  auto worker = [&](int thread_index) {
    const sim::GraspTrialRunner* runner = runners[thread_index].get();
    for (std::size_t i = thread_index; i < grasps.size(); i += threads) {
      GraspEvaluation& out = results[i];
      const core::Grasp& grasp = grasps[i];
      if (request.deadline && std::chrono::steady_clock::now() > *request.deadline) {
        out.valid = false;
        out.message = "not evaluated: the time budget ran out";
        continue;
      }
      const std::string problem =
          core::graspProblem(grasp, gripper_.minOpening(), gripper_.maxOpening());
      if (!problem.empty()) {
        out.valid = false;
        out.message = "invalid grasp: " + problem;
        continue;
      }
      core::Grasp in_object = grasp;
      in_object.pose = to_object * grasp.pose;

      const double opening = config_.collision_at_max_opening ? gripper_.maxOpening()
                                                              : gripper_.clampOpening(grasp.width);
      core::Grasp in_scene = request.with_table ? grasp : in_object;
      const quality::CollisionReport collision = collision_.check(in_scene, scene, opening);
      out.collision_free = collision.collisionFree();

      try {
        const quality::GraspQuality q = quality::evaluateGraspQuality(
            *object.contacts, in_object.pose, std::max(grasp.width, 1e-4),
            object.mass_properties.com, object.torque_scale, config_.quality);
        out.contacts_found = q.contacts_found;
        out.antipodal = q.antipodal;
        out.force_closure = q.force_closure;
        out.epsilon = q.epsilon;
        out.volume = q.volume;
        out.distance_to_center = q.distance_to_center;
      } catch (const std::exception& e) {
        out.message = std::string("analytic quality: ") + e.what();
      }

      if (!out.collision_free) {
        std::ostringstream why;
        why << "collides at the pre-grasp opening:";
        for (const auto& name : collision.colliding) why << " " << name;
        out.message = why.str();
        continue;
      }
      if (!runner) continue;
      const sim::TrialResult trial = runner->run(in_object);
      out.physics_run = trial.valid;
      out.success = trial.success;
      out.motion_closing_linear = trial.motion_closing_linear;
      out.motion_closing_angular = trial.motion_closing_angular;
      out.motion_shaking_linear = trial.motion_shaking_linear;
      out.motion_shaking_angular = trial.motion_shaking_angular;
      if (!trial.success) out.message = trial.failure_reason;
    }
  };

  if (threads == 1) {
    worker(0);
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker, t);
    for (auto& thread : pool) thread.join();
  }
  return results;
}

}  // namespace graspldm_ros::evaluator
