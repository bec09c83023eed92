#include "graspldm_ros/sim/sim_world.h"
#include "graspldm_ros/sim/bullet_conversions.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <btBulletDynamicsCommon.h>

namespace graspldm_ros::sim {
namespace {

bool isFinite(const Eigen::Isometry3d& pose) { return pose.matrix().allFinite(); }

void requirePositive(double value, const char* what) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    std::ostringstream os;
    os << "SimWorldOptions: " << what << " must be positive and finite, got " << value;
    throw std::invalid_argument(os.str());
  }
}

void requireNonNegative(double value, const char* what) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    std::ostringstream os;
    os << "SimWorldOptions: " << what << " must be >= 0 and finite, got " << value;
    throw std::invalid_argument(os.str());
  }
}

/// Smallest signed distance between a candidate and the world's objects (table / walls ignored).
struct MinDistanceCallback : btCollisionWorld::ContactResultCallback {
  const btCollisionObject* candidate = nullptr;
  double min_distance = std::numeric_limits<double>::infinity();

  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* a, int, int,
                           const btCollisionObjectWrapper* b, int, int) override {
    const btCollisionObject* other =
        a->getCollisionObject() == candidate ? b->getCollisionObject() : a->getCollisionObject();
    if (SimWorld::objectIdOf(other) > 0) {
      min_distance = std::min(min_distance, static_cast<double>(cp.getDistance()));
    }
    return 0;
  }
};

}  // namespace

void SimWorldOptions::validate() const {
  requirePositive(time_step, "time_step");
  if (solver_iterations < 1) {
    throw std::invalid_argument("SimWorldOptions: solver_iterations must be >= 1, got " +
                                std::to_string(solver_iterations));
  }
  if (!gravity.allFinite()) throw std::invalid_argument("SimWorldOptions: gravity must be finite");
  if (!std::isfinite(table_height)) {
    throw std::invalid_argument("SimWorldOptions: table_height must be finite");
  }
  requireNonNegative(table_friction, "table_friction");
  requireNonNegative(rolling_friction, "rolling_friction");
  requireNonNegative(spinning_friction, "spinning_friction");
  requireNonNegative(restitution, "restitution");
  requireNonNegative(linear_damping, "linear_damping");
  requireNonNegative(angular_damping, "angular_damping");
  if (linear_damping > 1.0 || angular_damping > 1.0) {
    throw std::invalid_argument("SimWorldOptions: damping must be in [0, 1]");
  }
  requireNonNegative(sleep_linear_velocity, "sleep_linear_velocity");
  requireNonNegative(sleep_angular_velocity, "sleep_angular_velocity");
  render.validate();
  scene.validate();
  for (const ObjectSpec& spec : object_set) {
    if (!spec.mesh || spec.mesh->empty()) {
      throw std::invalid_argument("SimWorldOptions: object '" + spec.type + "' has no mesh");
    }
    if (!(spec.density > 0.0) || !std::isfinite(spec.density)) {
      throw std::invalid_argument("SimWorldOptions: object '" + spec.type +
                                  "' needs a positive density, got " +
                                  std::to_string(spec.density));
    }
    if (!(spec.friction >= 0.0) || !std::isfinite(spec.friction)) {
      throw std::invalid_argument("SimWorldOptions: object '" + spec.type +
                                  "' needs a friction >= 0, got " + std::to_string(spec.friction));
    }
  }
}

/// A Bullet shape shared by all objects of one kind.
struct SimWorld::SharedShape {
  std::shared_ptr<const ObjectGeometry> geometry;
  std::unique_ptr<BulletObjectShape> bullet;
};

struct SimWorld::Entry {
  SimObject info;
  std::shared_ptr<SharedShape> shape;
  std::unique_ptr<btRigidBody> body;
  Eigen::Isometry3d mesh_in_principal = Eigen::Isometry3d::Identity();
};

struct SimWorld::StaticBox {
  std::unique_ptr<btBoxShape> shape;
  std::unique_ptr<btRigidBody> body;
};

SimWorld::SimWorld(SimWorldOptions options) : options_(std::move(options)) {
  options_.validate();
  object_set_ = options_.object_set.empty() ? makeObjectSet() : options_.object_set;
  // Collision geometry for every kind now: a bad mesh fails here rather than in the middle of
  // a scene, and a slow decomposition (HACD) is paid once, before the first reset().
  for (const ObjectSpec& spec : object_set_) shapeFor(spec);
  createWorld();
}

SimWorld::~SimWorld() { destroyWorld(); }

void SimWorld::destroyWorld() {
  if (world_) {
    for (auto& e : objects_) world_->removeRigidBody(e->body.get());
    for (auto& [handle, box] : static_boxes_) world_->removeRigidBody(box->body.get());
    if (table_body_) world_->removeRigidBody(table_body_.get());
  }
  objects_.clear();
  static_boxes_.clear();
  world_.reset();
  solver_.reset();
  broadphase_.reset();
  dispatcher_.reset();
  collision_config_.reset();
  table_body_.reset();
  table_shape_.reset();
}

void SimWorld::createWorld() {
  // Every part of the Bullet world is new, so nothing (pair cache, solver state, warm-starting
  // impulses) carries over from an earlier scene: that is what makes scenes reproducible.
  collision_config_ = std::make_unique<btDefaultCollisionConfiguration>();
  dispatcher_ = std::make_unique<btCollisionDispatcher>(collision_config_.get());
  broadphase_ = std::make_unique<btDbvtBroadphase>();
  solver_ = std::make_unique<btSequentialImpulseConstraintSolver>();
  world_ = std::make_unique<btDiscreteDynamicsWorld>(dispatcher_.get(), broadphase_.get(),
                                                     solver_.get(), collision_config_.get());
  world_->setGravity(toBt(options_.gravity));
  btContactSolverInfo& info = world_->getSolverInfo();
  info.m_numIterations = options_.solver_iterations;
  info.m_splitImpulse = 1;
  // Two friction directions per contact: with one (along the current slip) a resting object
  // creeps sideways on a slope of neighbours.
  info.m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;

  table_shape_ = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1),
                                                      static_cast<btScalar>(options_.table_height));
  btRigidBody::btRigidBodyConstructionInfo table_info(0, nullptr, table_shape_.get());
  table_body_ = std::make_unique<btRigidBody>(table_info);
  table_body_->setFriction(static_cast<btScalar>(options_.table_friction));
  table_body_->setRestitution(static_cast<btScalar>(options_.restitution));
  table_body_->setUserIndex(0);
  world_->addRigidBody(table_body_.get());

  render_scene_.clear();
  render_scene_.push_back(
      makePlane(0, Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, options_.table_height)), 10.0));
  next_id_ = 1;
  steps_ = 0;
  step_remainder_ = 0.0;
  ++generation_;
}

void SimWorld::clear() {
  destroyWorld();
  createWorld();
}

SceneReport SimWorld::reset(SceneType type, std::uint32_t seed, int count) {
  return buildScene(*this, type, seed, count, object_set_, options_.scene);
}

SceneReport SimWorld::reset(const std::string& scene_type, std::uint32_t seed, int count) {
  return reset(parseSceneType(scene_type), seed, count);
}

std::shared_ptr<SimWorld::SharedShape> SimWorld::shapeFor(const ObjectSpec& spec) {
  if (!spec.mesh || spec.mesh->empty()) {
    throw std::invalid_argument("SimWorld::addObject: object '" + spec.type + "' has no mesh");
  }
  std::shared_ptr<const ObjectGeometry> geometry = objectGeometry(*spec.mesh, options_.collision);
  const auto key = std::make_pair(geometry.get(), spec.density);
  auto it = shape_cache_.find(key);
  if (it != shape_cache_.end()) return it->second;
  auto shared = std::make_shared<SharedShape>();
  shared->geometry = geometry;
  shared->bullet = buildBulletShape(*geometry, spec.density, options_.bullet_shape);
  shape_cache_.emplace(key, shared);
  return shared;
}

std::string SimWorld::addObject(const ObjectSpec& spec, const Eigen::Isometry3d& world_from_mesh) {
  if (!isFinite(world_from_mesh)) {
    throw std::invalid_argument("SimWorld::addObject: pose of '" + spec.type + "' is not finite");
  }
  std::shared_ptr<SharedShape> shape = shapeFor(spec);
  const BulletObjectShape& bullet = *shape->bullet;

  auto e = std::make_unique<Entry>();
  e->info.id = next_id_++;
  e->info.name = "object_" + std::to_string(e->info.id);
  e->info.type = spec.type;
  e->info.mesh = spec.mesh;
  e->info.geometry = shape->geometry;
  e->info.mass = bullet.mass;
  e->info.friction = spec.friction;
  e->shape = shape;
  e->mesh_in_principal = bullet.principal_in_mesh.inverse();

  btRigidBody::btRigidBodyConstructionInfo info(static_cast<btScalar>(bullet.mass), nullptr,
                                                bullet.shape, toBt(bullet.principal_moments));
  info.m_startWorldTransform = toBt(world_from_mesh * bullet.principal_in_mesh);
  info.m_friction = static_cast<btScalar>(spec.friction);
  info.m_rollingFriction = static_cast<btScalar>(options_.rolling_friction);
  info.m_spinningFriction = static_cast<btScalar>(options_.spinning_friction);
  info.m_restitution = static_cast<btScalar>(options_.restitution);
  info.m_linearDamping = static_cast<btScalar>(options_.linear_damping);
  info.m_angularDamping = static_cast<btScalar>(options_.angular_damping);
  info.m_linearSleepingThreshold = static_cast<btScalar>(options_.sleep_linear_velocity);
  info.m_angularSleepingThreshold = static_cast<btScalar>(options_.sleep_angular_velocity);
  e->body = std::make_unique<btRigidBody>(info);
  e->body->setUserIndex(e->info.id);
  e->info.body = e->body.get();
  world_->addRigidBody(e->body.get());

  SceneMesh mesh;
  mesh.id = e->info.id;
  mesh.world_from_mesh = world_from_mesh;
  mesh.vertices = spec.mesh->vertices();
  mesh.triangles = spec.mesh->triangles();
  render_scene_.push_back(std::move(mesh));

  const std::string name = e->info.name;
  objects_.push_back(std::move(e));
  return name;
}

std::string SimWorld::unknownObjectMessage(const std::string& name) const {
  std::ostringstream os;
  os << "unknown object '" << name << "'; ";
  if (objects_.empty()) {
    os << "the world has no objects";
  } else {
    os << "the world has ";
    for (std::size_t i = 0; i < objects_.size(); ++i) {
      os << (i ? ", " : "") << objects_[i]->info.name;
    }
  }
  return os.str();
}

SimWorld::Entry& SimWorld::entry(const std::string& name) {
  for (auto& e : objects_) {
    if (e->info.name == name) return *e;
  }
  throw std::invalid_argument(unknownObjectMessage(name));
}

const SimWorld::Entry& SimWorld::entry(const std::string& name) const {
  for (const auto& e : objects_) {
    if (e->info.name == name) return *e;
  }
  throw std::invalid_argument(unknownObjectMessage(name));
}

void SimWorld::removeObject(const std::string& name) {
  auto it = std::find_if(objects_.begin(), objects_.end(),
                         [&](const std::unique_ptr<Entry>& e) { return e->info.name == name; });
  if (it == objects_.end()) throw std::invalid_argument(unknownObjectMessage(name));
  const int id = (*it)->info.id;
  world_->removeRigidBody((*it)->body.get());
  objects_.erase(it);
  render_scene_.erase(std::remove_if(render_scene_.begin() + 1, render_scene_.end(),
                                     [id](const SceneMesh& m) { return m.id == id; }),
                      render_scene_.end());
  // Sleeping bodies do not notice that their support vanished: wake everything.
  for (auto& e : objects_) e->body->activate(true);
}

bool SimWorld::hasObject(const std::string& name) const {
  return std::any_of(objects_.begin(), objects_.end(),
                     [&](const std::unique_ptr<Entry>& e) { return e->info.name == name; });
}

std::vector<std::string> SimWorld::objectNames() const {
  std::vector<std::string> names;
  names.reserve(objects_.size());
  for (const auto& e : objects_) names.push_back(e->info.name);
  return names;
}

const SimObject& SimWorld::object(const std::string& name) const { return entry(name).info; }

Eigen::Isometry3d SimWorld::objectPose(const std::string& name) const {
  const Entry& e = entry(name);
  return fromBt(e.body->getWorldTransform()) * e.mesh_in_principal;
}

std::vector<ObjectPose> SimWorld::objectPoses() const {
  std::vector<ObjectPose> poses;
  poses.reserve(objects_.size());
  for (const auto& e : objects_) {
    poses.push_back(
        {e->info.id, e->info.name, fromBt(e->body->getWorldTransform()) * e->mesh_in_principal});
  }
  return poses;
}

btRigidBody* SimWorld::body(const std::string& name) {
  for (auto& e : objects_) {
    if (e->info.name == name) return e->body.get();
  }
  return nullptr;
}

btRigidBody* SimWorld::tableBody() { return table_body_.get(); }

int SimWorld::objectIdOf(const btCollisionObject* object) {
  if (!object) return 0;
  return std::max(0, object->getUserIndex());
}

bool SimWorld::wouldTouchObjects(const ObjectSpec& spec, const Eigen::Isometry3d& world_from_mesh,
                                 double clearance) {
  if (!isFinite(world_from_mesh)) {
    throw std::invalid_argument("SimWorld::wouldTouchObjects: pose is not finite");
  }
  std::shared_ptr<SharedShape> shape = shapeFor(spec);
  btCollisionObject candidate;
  candidate.setCollisionShape(shape->bullet->shape);
  candidate.setWorldTransform(toBt(world_from_mesh * shape->bullet->principal_in_mesh));
  candidate.setUserIndex(-1);
  MinDistanceCallback callback;
  callback.candidate = &candidate;
  // Report pairs up to `clearance` apart (contactTest otherwise stops at touching).
  callback.m_closestDistanceThreshold = static_cast<btScalar>(std::max(0.0, clearance));
  world_->contactTest(&candidate, callback);
  return callback.min_distance <= clearance;
}

int SimWorld::addStaticBox(const Eigen::Vector3d& half_extents, const Eigen::Isometry3d& pose,
                           double friction) {
  if (!(half_extents.array() > 0.0).all() || !half_extents.allFinite() || !isFinite(pose)) {
    throw std::invalid_argument(
        "SimWorld::addStaticBox: half extents must be positive, pose finite");
  }
  auto box = std::make_unique<StaticBox>();
  box->shape = std::make_unique<btBoxShape>(toBt(half_extents));
  box->shape->setMargin(static_cast<btScalar>(
      std::min(0.001, 0.1 * half_extents.minCoeff())));  // Bullet's 4 cm default is far too big
  box->shape->initializePolyhedralFeatures();
  btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, box->shape.get());
  info.m_startWorldTransform = toBt(pose);
  info.m_friction = static_cast<btScalar>(friction);
  box->body = std::make_unique<btRigidBody>(info);
  box->body->setUserIndex(0);
  world_->addRigidBody(box->body.get());
  const int handle = next_static_handle_++;
  static_boxes_.emplace(handle, std::move(box));
  return handle;
}

void SimWorld::removeStaticBox(int handle) {
  auto it = static_boxes_.find(handle);
  if (it == static_boxes_.end()) return;
  world_->removeRigidBody(it->second->body.get());
  static_boxes_.erase(it);
  for (auto& e : objects_) e->body->activate(true);
}

int SimWorld::step(double dt) {
  if (!(dt >= 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("SimWorld::step: dt must be >= 0 and finite, got " +
                                std::to_string(dt));
  }
  const double h = options_.time_step;
  step_remainder_ += dt;
  // A small tolerance so that e.g. 240 calls of 1/240 s take exactly 240 steps despite rounding.
  const int n = static_cast<int>(std::floor(step_remainder_ / h + 1e-9));
  step_remainder_ = std::max(0.0, step_remainder_ - n * h);
  stepFixed(n);
  return n;
}

void SimWorld::stepFixed(int n) {
  const btScalar h = static_cast<btScalar>(options_.time_step);
  for (int i = 0; i < n; ++i) {
    // maxSubSteps = 0: exactly one step of h, no interpolation of motion states.
    world_->stepSimulation(h, 0, h);
    ++steps_;
  }
}

bool SimWorld::atRest(double linear_velocity, double angular_velocity) const {
  for (const auto& e : objects_) {
    if (e->body->getLinearVelocity().length() > linear_velocity) return false;
    if (e->body->getAngularVelocity().length() > angular_velocity) return false;
  }
  return true;
}

void SimWorld::renderDepth(const Eigen::Isometry3d& camera_from_world,
                           const CameraIntrinsics& intrinsics, cv::Mat& depth, cv::Mat* mask) {
  const bool same =
      renderer_ && renderer_->intrinsics().width == intrinsics.width &&
      renderer_->intrinsics().height == intrinsics.height &&
      renderer_->intrinsics().fx == intrinsics.fx && renderer_->intrinsics().fy == intrinsics.fy &&
      renderer_->intrinsics().cx == intrinsics.cx && renderer_->intrinsics().cy == intrinsics.cy;
  if (!same) renderer_ = std::make_unique<DepthRenderer>(intrinsics, options_.render);
  // render_scene_[0] is the table; the rest follow objects_ in order.
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    const Entry& e = *objects_[i];
    render_scene_[i + 1].world_from_mesh =
        fromBt(e.body->getWorldTransform()) * e.mesh_in_principal;
  }
  renderer_->render(render_scene_, camera_from_world, depth, mask);
}

}  // namespace graspldm_ros::sim
