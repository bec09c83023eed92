#include "graspldm_ros/data/grasp_sampler.h"
#include "graspldm_ros/core/hashing.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace graspldm_ros::data {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInsideStart = 1e-5;  // each ray segment starts this far past the last hit
constexpr int kMaxCrossings = 16;      // surfaces followed along one ray

using core::splitmix64;

/// Area-weighted triangle picking and outward normals of one mesh.
class Surface {
 public:
  explicit Surface(const core::Mesh& mesh) : mesh_(mesh) {
    const Eigen::Matrix3Xd& v = mesh.vertices();
    const Eigen::Matrix3Xi& t = mesh.triangles();
    // An inward-wound closed mesh would turn every normal test around.
    const bool flipped = mesh.check().closed && mesh.massProperties(1.0).flipped;
    cdf_.reserve(static_cast<std::size_t>(t.cols()));
    normals_.resize(3, t.cols());
    double total = 0.0;
    for (Eigen::Index i = 0; i < t.cols(); ++i) {
      const Eigen::Vector3d a = v.col(t(0, i)), b = v.col(t(1, i)), c = v.col(t(2, i));
      const Eigen::Vector3d cross = (b - a).cross(c - a);
      const double norm = cross.norm();
      total += 0.5 * norm;
      cdf_.push_back(total);
      normals_.col(i) = norm > 0.0 ? Eigen::Vector3d((flipped ? -1.0 : 1.0) * cross / norm)
                                   : Eigen::Vector3d::Zero();
    }
    if (!(total > 0.0)) throw std::invalid_argument("GraspSampler: the mesh has no area");
  }

  /// A uniformly distributed surface point and its triangle.
  Eigen::Vector3d point(Random& rng, Eigen::Index* triangle) const {
    const double target = rng.uniform() * cdf_.back();
    auto it = std::upper_bound(cdf_.begin(), cdf_.end(), target);
    if (it == cdf_.end()) --it;
    const Eigen::Index i = it - cdf_.begin();
    const Eigen::Matrix3Xd& v = mesh_.vertices();
    const Eigen::Matrix3Xi& t = mesh_.triangles();
    const double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
    *triangle = i;
    return (1.0 - r1) * v.col(t(0, i)) + r1 * (1.0 - r2) * v.col(t(1, i)) +
           r1 * r2 * v.col(t(2, i));
  }

  Eigen::Vector3d normal(Eigen::Index triangle) const { return normals_.col(triangle); }

 private:
  const core::Mesh& mesh_;
  std::vector<double> cdf_;
  Eigen::Matrix3Xd normals_;
};

/// Two unit vectors completing `axis` to an orthonormal basis.
void orthonormalBasis(const Eigen::Vector3d& axis, Eigen::Vector3d* a, Eigen::Vector3d* b) {
  *a = axis.unitOrthogonal();
  *b = axis.cross(*a);
}

void requireFinite(double value, const char* name, bool positive = false) {
  if (!std::isfinite(value) || value < 0.0 || (positive && value == 0.0)) {
    throw std::invalid_argument(std::string("SamplerConfig: ") + name + " must be finite and " +
                                (positive ? "> 0" : ">= 0"));
  }
}

}  // namespace

void SamplerConfig::validate() const {
  if (num_grasps < 0) throw std::invalid_argument("SamplerConfig: num_grasps must be >= 0");
  if (!(negative_fraction >= 0.0 && negative_fraction <= 1.0)) {
    throw std::invalid_argument("SamplerConfig: negative_fraction must be in [0, 1]");
  }
  if (!(max_colliding_fraction >= 0.0 && max_colliding_fraction <= 1.0)) {
    throw std::invalid_argument("SamplerConfig: max_colliding_fraction must be in [0, 1]");
  }
  requireFinite(friction, "friction", true);
  requireFinite(sample_cone_angle, "sample_cone_angle");
  if (sample_cone_angle > std::atan(friction)) {
    throw std::invalid_argument("SamplerConfig: sample_cone_angle must be <= atan(friction)");
  }
  requireFinite(width_margin, "width_margin");
  requireFinite(min_width, "min_width");
  requireFinite(max_depth_offset, "max_depth_offset");
  requireFinite(negative_offset_sigma, "negative_offset_sigma");
  if (max_attempts_per_grasp < 1) {
    throw std::invalid_argument("SamplerConfig: max_attempts_per_grasp must be >= 1");
  }
}

GraspSampler::GraspSampler(const core::GripperModel& gripper, SamplerConfig config)
    : gripper_(gripper), config_(std::move(config)), collision_(gripper) {
  config_.validate();
  if (gripper_.maxOpening() - config_.width_margin <=
      std::max(config_.min_width, gripper_.minOpening() + config_.width_margin)) {
    throw std::invalid_argument("GraspSampler: width_margin leaves no usable opening");
  }
}

std::vector<GraspCandidate> GraspSampler::sample(const core::Mesh& mesh, std::uint64_t seed,
                                                 SamplerStats* stats) const {
  const quality::ContactFinder finder(mesh.vertices(), mesh.triangles());
  return sample(mesh, finder, seed, stats);
}

namespace {

/// One sample() call: the object's surface and collision scene, the limits that follow from
/// the config and the gripper, the random stream and the counts, so that each step of drawing
/// a candidate (far side, friction cones, refinement, roll, collision) is a method. The draws
/// from `rng_` happen in one fixed order: the same seed gives the same candidates.
class SamplingRun {
 public:
  SamplingRun(const core::Mesh& mesh, const quality::ContactFinder& finder,
              const core::GripperModel& gripper, const quality::GripperCollisionChecker& collision,
              const SamplerConfig& config, std::uint64_t seed);
  std::vector<GraspCandidate> run(SamplerStats& stats);

 private:
  enum class Cast { kHit, kTooWide, kTooThin, kNoHit };
  void sampleAntipodal();
  void sampleNegative();
  Cast castFarSide(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double* width, int* far_hit);
  bool insideCones(const Eigen::Vector3d& d, const Eigen::Vector3d& n_p,
                   const Eigen::Vector3d& n_q) const;
  bool refineClosing(const Eigen::Vector3d& p, const Eigen::Vector3d& n_p, Eigen::Vector3d& d,
                     double& width, int& hit);
  bool rollAboveTable(const Eigen::Vector3d& p, const Eigen::Vector3d& q, double depth,
                      double roll_u, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                      double& roll);
  bool collisionFree(const core::Grasp& g) const {
    return collision_.check(g, scene_, opening_, check_).collisionFree();
  }

  const quality::ContactFinder& finder_;
  const core::GripperModel& gripper_;
  const quality::GripperCollisionChecker& collision_;
  const SamplerConfig& config_;
  const Surface surface_;
  quality::CollisionScene scene_;
  quality::CheckOptions check_;
  const double opening_, tcp_depth_, max_width_, min_width_;
  const double cos_cone_, cos_tilt_, ray_length_;
  std::size_t colliding_cap_ = 0;
  Random rng_;
  SamplerStats stats_;
  std::vector<GraspCandidate> out_;
};

/// A gripper that closes fully (Panda) holds any thickness; one with a minimum opening (WidowX)
/// needs the feature that much wider, plus the margin.
double minFeatureWidth(const core::GripperModel& gripper, const SamplerConfig& config) {
  return gripper.minOpening() > 0.0
             ? std::max(config.min_width, gripper.minOpening() + config.width_margin)
             : config.min_width;
}

SamplingRun::SamplingRun(const core::Mesh& mesh, const quality::ContactFinder& finder,
                         const core::GripperModel& gripper,
                         const quality::GripperCollisionChecker& collision,
                         const SamplerConfig& config, std::uint64_t seed)
    : finder_(finder),
      gripper_(gripper),
      collision_(collision),
      config_(config),
      surface_(mesh),
      opening_(collision.preGraspOpening()),
      tcp_depth_(gripper.tcpDepth()),
      max_width_(gripper.maxOpening() - config.width_margin),
      min_width_(minFeatureWidth(gripper, config)),
      cos_cone_(std::cos(std::atan(config.friction))),
      cos_tilt_(std::cos(config.sample_cone_angle)),
      ray_length_(1.01 * finder.bounds().diagonal().norm() + 2.0 * kInsideStart),
      rng_(seed) {
  scene_.addMesh("object", mesh);
  if (config_.resting_on_table) scene_.addTable(0.0);
  check_.first_contact_only = true;
}

std::vector<GraspCandidate> SamplingRun::run(SamplerStats& stats) {
  const auto total = static_cast<std::size_t>(config_.num_grasps);
  const auto antipodal_target = static_cast<std::size_t>(
      std::llround(static_cast<double>(total) * (1.0 - config_.negative_fraction)));
  const std::size_t negative_target = total - antipodal_target;
  colliding_cap_ = static_cast<std::size_t>(
      std::floor(config_.max_colliding_fraction * static_cast<double>(antipodal_target)));
  const std::size_t budget = total * static_cast<std::size_t>(config_.max_attempts_per_grasp);
  out_.reserve(total);
  while (stats_.antipodal < antipodal_target && stats_.surface_samples < budget) {
    ++stats_.surface_samples;
    sampleAntipodal();
  }
  // Negatives: random orientation, TCP scattered around the surface; the budget only guards
  // against a table plane that rejects everything.
  std::size_t negative_attempts = 0;
  while (stats_.negatives < negative_target &&
         negative_attempts <
             negative_target * static_cast<std::size_t>(config_.max_attempts_per_grasp)) {
    ++negative_attempts;
    sampleNegative();
  }
  stats = stats_;
  return std::move(out_);
}

/// One surface sample: an antipodal candidate, or a rejection counted in the stats.
void SamplingRun::sampleAntipodal() {
  Eigen::Index tri = 0;
  const Eigen::Vector3d p = surface_.point(rng_, &tri);
  const Eigen::Vector3d n_p = surface_.normal(tri);
  // Closing direction: uniform on the cap of half-angle sample_cone_angle around −n.
  const double cos_a = 1.0 - rng_.uniform() * (1.0 - cos_tilt_);
  const double sin_a = std::sqrt(std::max(0.0, 1.0 - cos_a * cos_a));
  const double beta = 2.0 * kPi * rng_.uniform();
  const double roll_u = rng_.uniform();
  const double depth = config_.max_depth_offset * (2.0 * rng_.uniform() - 1.0);
  if (n_p.squaredNorm() == 0.0) return;
  Eigen::Vector3d e1, e2;
  orthonormalBasis(-n_p, &e1, &e2);
  Eigen::Vector3d d =
      (cos_a * -n_p + sin_a * (std::cos(beta) * e1 + std::sin(beta) * e2)).normalized();

  double width = 0.0;
  int hit = -1;
  const Cast cast = castFarSide(p, d, &width, &hit);
  if (cast != Cast::kHit) {
    if (cast == Cast::kTooWide) {
      ++stats_.rejected_width;
    } else if (cast == Cast::kTooThin) {
      ++stats_.rejected_thin;
    } else {
      ++stats_.rejected_no_hit;
    }
    return;
  }
  if (!insideCones(d, n_p, surface_.normal(hit)) && !refineClosing(p, n_p, d, width, hit)) {
    ++stats_.rejected_friction;
    return;
  }
  const Eigen::Vector3d q = p + width * d;
  const Eigen::Vector3d n_q = surface_.normal(hit);
  Eigen::Vector3d a, b;
  orthonormalBasis(d, &a, &b);
  double roll = 2.0 * kPi * roll_u;
  if (config_.resting_on_table && !rollAboveTable(p, q, depth, roll_u, a, b, roll)) {
    ++stats_.rejected_below_table;
    return;
  }
  const Eigen::Vector3d z = std::cos(roll) * a + std::sin(roll) * b;
  core::Grasp grasp;
  grasp.width = gripper_.maxOpening();
  grasp.pose.linear().col(0) = d;
  grasp.pose.linear().col(1) = z.cross(d);
  grasp.pose.linear().col(2) = z;
  const Eigen::Vector3d tcp = 0.5 * (p + q) + depth * z;
  grasp.pose.translation() = tcp - tcp_depth_ * z;
  if (config_.resting_on_table && grasp.pose.translation().z() < 0.0) {
    ++stats_.rejected_below_table;
    return;
  }
  const bool free = collisionFree(grasp);
  if (!free) {
    if (stats_.colliding_kept >= colliding_cap_) {
      ++stats_.colliding_dropped;
      return;
    }
    ++stats_.colliding_kept;
  }
  GraspCandidate c;
  c.grasp = grasp;
  c.kind = CandidateKind::kAntipodal;
  c.collision_free = free;
  c.contacts[0] = p;
  c.contacts[1] = q;
  c.normals[0] = n_p;
  c.normals[1] = n_q;
  c.width = width;
  out_.push_back(c);
  ++stats_.antipodal;
}

/// One random near-surface negative, or a rejection below the table.
void SamplingRun::sampleNegative() {
  Eigen::Index tri = 0;
  const Eigen::Vector3d p = surface_.point(rng_, &tri);
  const Eigen::Vector3d offset(rng_.normal(), rng_.normal(), rng_.normal());
  core::Grasp grasp;
  grasp.width = gripper_.maxOpening();
  grasp.pose.linear() = rng_.rotation().toRotationMatrix();
  const Eigen::Vector3d z = grasp.pose.linear().col(2);
  grasp.pose.translation() = p + config_.negative_offset_sigma * offset - tcp_depth_ * z;
  if (config_.resting_on_table && grasp.pose.translation().z() < 0.0) {
    ++stats_.rejected_below_table;
    return;
  }
  GraspCandidate c;
  c.grasp = grasp;
  c.kind = CandidateKind::kNegative;
  c.collision_free = collisionFree(grasp);
  if (!c.collision_free) ++stats_.negatives_colliding;
  out_.push_back(c);
  ++stats_.negatives;
}

/// Far side of the ray from p along d: every surface where the ray leaves the solid is a
/// possible far side (a mug's ray leaves its near wall and, after the cavity, its far wall: a
/// rim grasp or a whole-body grasp); one in the opening range is chosen at random.
SamplingRun::Cast SamplingRun::castFarSide(const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                                           double* width, int* far_hit) {
  int exits_in_range = 0, exits_too_thin = 0, exits_too_wide = 0;
  double travelled = kInsideStart;
  for (int crossing = 0; crossing < kMaxCrossings; ++crossing) {
    double t = 0.0;
    int hit = -1;
    if (travelled > max_width_ || !finder_.raycast(p + travelled * d, d, ray_length_, &t, &hit)) {
      break;
    }
    travelled += t;
    if (surface_.normal(hit).dot(d) > 0.0) {  // leaving the solid
      if (travelled < min_width_) {
        ++exits_too_thin;
      } else if (travelled > max_width_) {
        ++exits_too_wide;
      } else if (rng_.uniform() * ++exits_in_range < 1.0) {  // reservoir: uniform choice
        *width = travelled;
        *far_hit = hit;
      }
    }
    travelled += kInsideStart;
  }
  if (exits_in_range > 0) return Cast::kHit;
  if (exits_too_wide > 0) return Cast::kTooWide;
  return exits_too_thin > 0 ? Cast::kTooThin : Cast::kNoHit;
}

bool SamplingRun::insideCones(const Eigen::Vector3d& d, const Eigen::Vector3d& n_p,
                              const Eigen::Vector3d& n_q) const {
  // Entering at p (inward normal −n_p along d), leaving at q (outward n_q along d).
  return -n_p.dot(d) >= cos_cone_ && n_q.dot(d) >= cos_cone_;
}

/// One antipodal refinement: close along the bisector of the two inward normals, which is the
/// direction both contacts agree on (on a cone or an ellipsoid the first ray's far side is
/// tilted the other way, so a tilted ray from a sloped side always fails the test although a
/// nearly level one across the axis passes it). The new ray finds its own far side, which must
/// pass the same test; nothing is relabelled or forced. True (d, width, hit replaced) when it
/// passes.
bool SamplingRun::refineClosing(const Eigen::Vector3d& p, const Eigen::Vector3d& n_p,
                                Eigen::Vector3d& d, double& width, int& hit) {
  if (!config_.refine_closing) return false;
  const Eigen::Vector3d bisector = -n_p + surface_.normal(hit);
  if (!(bisector.squaredNorm() > 1e-12)) return false;
  const Eigen::Vector3d d2 = bisector.normalized();
  double width2 = 0.0;
  int hit2 = -1;
  if (!(-n_p.dot(d2) >= cos_cone_ && castFarSide(p, d2, &width2, &hit2) == Cast::kHit &&
        insideCones(d2, n_p, surface_.normal(hit2)))) {
    return false;
  }
  d = d2;
  width = width2;
  hit = hit2;
  ++stats_.refined;
  return true;
}

/// Roll about the closing axis with a table: uniform over the rolls whose base stays above it
/// (the same distribution as drawing any roll and rejecting those below the table, without
/// wasting the surface sample). Base height = mid_z + (depth − tcp_depth)·z_z. False when no
/// roll keeps the base above the table; `roll` keeps the uniform roll when every roll does.
bool SamplingRun::rollAboveTable(const Eigen::Vector3d& p, const Eigen::Vector3d& q, double depth,
                                 double roll_u, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                 double& roll) {
  const double mid_z = 0.5 * (p.z() + q.z());
  const double amplitude = std::hypot(a.z(), b.z());  // z_z = amplitude · cos(roll − phase)
  const double limit = mid_z / (tcp_depth_ - depth);  // z_z ≤ limit keeps the base above
  if (!(amplitude > 1e-12 && limit < amplitude)) return true;
  if (limit <= -amplitude) return false;
  const double phase = std::atan2(b.z(), a.z());
  const double lo = std::acos(limit / amplitude);  // allowed: roll − phase ∈ [lo, 2π − lo]
  roll = phase + lo + roll_u * (2.0 * (kPi - lo));
  return true;
}

}  // namespace

std::vector<GraspCandidate> GraspSampler::sample(const core::Mesh& mesh,
                                                 const quality::ContactFinder& finder,
                                                 std::uint64_t seed,
                                                 SamplerStats* stats_out) const {
  SamplerStats stats;
  std::vector<GraspCandidate> out =
      SamplingRun(mesh, finder, gripper_, collision_, config_, seed).run(stats);
  if (stats_out) *stats_out = stats;
  return out;
}

std::uint64_t seedFromName(const std::string& name, std::uint64_t base) {
  return splitmix64(core::fnv1a64(name) ^ splitmix64(base));
}

std::uint64_t subSeed(std::uint64_t seed, std::uint64_t index) {
  return splitmix64(seed ^ splitmix64(index + 0x632be59bd9b4e019ull));
}

Random::Random(std::uint64_t seed) : engine_(seed) {}

double Random::uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double Random::uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

double Random::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * kPi * u2);
  has_spare_ = true;
  return r * std::cos(2.0 * kPi * u2);
}

Eigen::Quaterniond Random::rotation() {
  // Shoemake's uniform quaternion.
  const double u1 = uniform(), u2 = uniform(), u3 = uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  return Eigen::Quaterniond(b * std::cos(2.0 * kPi * u3), a * std::sin(2.0 * kPi * u2),
                            a * std::cos(2.0 * kPi * u2), b * std::sin(2.0 * kPi * u3));
}

}  // namespace graspldm_ros::data
