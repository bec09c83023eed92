// evaluate_trials: how far the Bullet grasp-trial labels of arbitrary meshes (e.g. scanned YCB
// meshes) can be trusted, where no reference labels exist.
//
//   evaluate_trials --mesh FILE [--mesh FILE ...] [--grasps N] [--poses K] [--seed S]
//                   [--protocol YAML] [--cache-dir DIR] [--thin M] [--no-real-mesh-check]
//                   [--no-table]
//                   [--csv PER_TRIAL.csv] [--summary SUMMARY.csv] [--jobs N] [--gripper NAME]
//
// Per mesh (metres, z up; moved so that its lowest point rests on the table z = 0):
//   - N antipodal, collision-free grasps of the project's sampler (data/grasp_sampler.h, as for
//     the dataset), each tried at K table poses of the object (pose 0 as given, the others turned
//     about the vertical and moved on the table: the physics is the same up to rounding), with the
//     table, as the dataset labels are made (--no-table: free-floating, as evaluate_acronym);
//   - repeatability: the share of grasps whose label is the same at every pose;
//   - thin parts: the same for grasps whose closing region (the sampled contacts' distance) is
//     thinner than --thin (handles, blades, rims);
//   - decomposition fidelity: of the trials the convex pieces hold, how many leave a finger more
//     than real_mesh_penetration inside the real triangle mesh or a pad more than real_mesh_gap
//     off it (sim::realMeshClearance, FCL), and the pieces' volume over the mesh volume.
// Prints a Markdown table (one row per mesh and one for all); --csv writes every trial,
// --summary the table. Trials run on core::parallelFor and are stored by index: the output is
// the same for any --jobs. `evaluate_trials --help` lists the options.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/core/worker_pool.h"
#include "graspldm_ros/data/grasp_sampler.h"
#include "graspldm_ros/quality/gripper_collision.h"
#include "graspldm_ros/report/progress.h"
#include "graspldm_ros/sim/collision_shapes.h"
#include "graspldm_ros/sim/grasp_trial.h"

namespace {

namespace gs = graspldm_ros;
namespace cli = graspldm_ros::core::cli;

struct Options {
  std::vector<std::string> meshes;
  std::string protocol, cache_dir, csv, summary, gripper = "panda", urdf_dir;
  int grasps = 60, poses = 3, jobs = 1, trace_grasp = -1, trace_pose = 0;
  std::uint64_t seed = 1;
  double thin = 0.01, lift = 0.0;
  bool no_real_mesh_check = false, no_table = false, quiet = false;
};

std::optional<int> parseArgs(int argc, char** argv, Options& o) {
  cli::Parser cli("evaluate_trials",
                  "Label repeatability, thin parts and decomposition fidelity of the Bullet grasp "
                  "trial on meshes without reference labels (e.g. scanned YCB meshes).");
  cli.add("--mesh", o.meshes, "mesh file (metres, z up); repeat for several", "FILE");
  cli.add("--grasps", o.grasps, "sampled antipodal collision-free grasps per mesh", 1, 100000);
  cli.add("--poses", o.poses, "table poses each grasp is tried at (the first as given)", 1, 16);
  cli.seed(o.seed, "sampler seed");
  cli.add("--protocol", o.protocol, "grasp-trial protocol YAML (the built-in defaults when empty)",
          "YAML");
  cli.add("--cache-dir", o.cache_dir, "cache of convex decompositions (the protocol's when empty)",
          "DIR");
  cli.add("--lift", o.lift, "the object's lowest point this far above the table (m)", 0.0, 0.1);
  cli.add("--thin", o.thin, "closing regions thinner than this are 'thin' (m)", 0.0, 1.0);
  cli.flag("--no-real-mesh-check", o.no_real_mesh_check,
           "switch the protocol's real-mesh checks off (labels by the convex pieces alone)");
  cli.flag("--no-table", o.no_table,
           "sample and try without the table (free-floating, as ACRONYM and evaluate_acronym)");
  cli.add("--csv", o.csv, "every trial as CSV", "PER_TRIAL.csv");
  cli.add("--summary", o.summary, "the table as CSV", "SUMMARY.csv");
  cli.jobs(o.jobs, "worker threads, one Bullet world each (outputs are the same for any N)");
  cli.add("--gripper", o.gripper, "gripper model", "NAME");
  cli.add("--urdf-dir", o.urdf_dir, "gripper URDF folder", "DIR");
  cli.flag("--quiet", o.quiet, "no progress line");
  cli.add("--trace-grasp", o.trace_grasp,
          "print the step-by-step trace (contacts in the hand frame) of this grasp of each mesh",
          -1, 100000);
  cli.add("--trace-pose", o.trace_pose, "the table pose of the traced trial", 0, 15);
  const auto exit = cli.parse(argc, argv);
  if (!exit && o.meshes.empty()) {
    std::cerr << "evaluate_trials: give at least one --mesh\n";
    return 2;
  }
  return exit;
}

std::string fmt(double v, int precision = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(precision);
  s << v;
  return s.str();
}

/// The object's pose on the table for pose k: k = 0 as given, then turned about z by multiples
/// of the golden angle and moved up to 10 cm, so no two poses share a yaw or a place.
Eigen::Isometry3d tablePose(int k) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (k == 0) return t;
  const double yaw = 2.399963 * k;  // golden angle, rad
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(0.1 * std::cos(1.3 * k), 0.1 * std::sin(1.3 * k), 0.0);
  return t;
}

Eigen::Isometry3d lifted(Eigen::Isometry3d pose, double lift) {
  pose.translation().z() += lift;
  return pose;
}

/// The mesh moved up or down so that its lowest vertex is at z = 0.
gs::core::Mesh restingOnTable(const gs::core::Mesh& mesh) {
  Eigen::Matrix3Xd v = mesh.vertices();
  const double z0 = v.row(2).minCoeff();
  v.row(2).array() -= z0;
  return gs::core::Mesh::fromArrays(v, mesh.triangles());
}

struct Trial {
  gs::sim::TrialResult result;
  bool held_by_pieces = false;  ///< success, or a success the real-mesh check failed
  double penetration = 0.0, gap = 0.0;
};

struct Row {
  std::string name;
  std::size_t grasps = 0, trials = 0, successes = 0, repeatable = 0;
  std::size_t thin = 0, thin_trials = 0, thin_successes = 0, thin_repeatable = 0;
  // The same by the convex pieces alone (before the real-mesh checks).
  std::size_t repeatable_pieces = 0, thin_repeatable_pieces = 0, thin_held = 0;
  std::size_t held = 0, penetrating = 0, off_surface = 0, rejected = 0;
  double pieces_volume_ratio = 0.0;
  std::size_t hulls = 0;
  double ms_per_trial = 0.0, wall = 0.0;

  void add(const Row& o) {
    grasps += o.grasps, trials += o.trials, successes += o.successes, repeatable += o.repeatable;
    thin += o.thin, thin_trials += o.thin_trials, thin_successes += o.thin_successes;
    thin_repeatable += o.thin_repeatable;
    repeatable_pieces += o.repeatable_pieces, thin_repeatable_pieces += o.thin_repeatable_pieces;
    thin_held += o.thin_held;
    held += o.held, penetrating += o.penetrating, off_surface += o.off_surface;
    rejected += o.rejected, wall += o.wall;
  }
};

double share(std::size_t a, std::size_t b) {
  return b ? static_cast<double>(a) / static_cast<double>(b) : 0.0;
}

std::string pct(std::size_t a, std::size_t b) { return b ? fmt(100.0 * share(a, b), 1) : "-"; }

Row evaluateMesh(const Options& opt, const std::string& path, const gs::core::GripperModel& gripper,
                 const gs::sim::TrialProtocol& protocol, std::ofstream* csv) {
  Row row;
  row.name = std::filesystem::path(path).stem().string();
  const gs::core::Mesh mesh = restingOnTable(gs::core::Mesh::load(path));
  const auto t0 = std::chrono::steady_clock::now();
  const auto geometry = gs::sim::objectGeometry(mesh, protocol.shapes);
  const auto real_mesh = gs::sim::realMeshScene(mesh);
  std::cerr << row.name << ": " << mesh.numTriangles() << " triangles, " << geometry->describe()
            << " ["
            << fmt(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2)
            << " s]\n";
  row.hulls = geometry->hulls.size();
  row.pieces_volume_ratio = geometry->pieces_volume / std::max(geometry->mesh_volume, 1e-12);

  // Antipodal, collision-free candidates only: the ones whose label is in question.
  gs::data::SamplerConfig sc;
  sc.negative_fraction = 0.0;
  sc.max_colliding_fraction = 0.0;
  sc.num_grasps = opt.grasps;
  sc.resting_on_table = !opt.no_table;
  const gs::data::GraspSampler sampler(gripper, sc);
  std::vector<gs::data::GraspCandidate> candidates;
  for (const auto& c : sampler.sample(mesh, opt.seed)) {
    if (c.kind == gs::data::CandidateKind::kAntipodal && c.collision_free) candidates.push_back(c);
  }
  const std::size_t n = candidates.size();
  const std::size_t k_poses = static_cast<std::size_t>(opt.poses);
  row.grasps = n;

  std::vector<Trial> trials(n * k_poses);
  // One runner per worker and pose (the object pose is part of the runner's object).
  std::vector<std::vector<std::unique_ptr<gs::sim::GraspTrialRunner>>> runners(
      static_cast<std::size_t>(opt.jobs));
  for (auto& r : runners) r.resize(k_poses);
  const gs::quality::GripperCollisionChecker checker(gripper);
  std::ostream quiet(nullptr);
  gs::report::ProgressBar bar(row.name, trials.size(), "trials", false,
                              opt.quiet ? &quiet : &std::cerr, 10.0);
  const auto t_trials = std::chrono::steady_clock::now();
  gs::core::parallelFor(trials.size(), opt.jobs, [&](std::size_t index, std::size_t worker) {
    const std::size_t i = index / k_poses, k = index % k_poses;
    auto& runner = runners[worker][k];
    if (!runner) {
      runner = std::make_unique<gs::sim::GraspTrialRunner>(gripper, protocol);
      runner->setObject(geometry, 150.0, 1.0, lifted(tablePose(static_cast<int>(k)), opt.lift),
                        real_mesh);
    }
    Trial& t = trials[index];
    t.result = runner->run(candidates[i].grasp);
    t.held_by_pieces = t.result.success || t.result.rejected_by_real_mesh;
    if (t.held_by_pieces) {
      const auto c = gs::sim::realMeshClearance(
          checker, *real_mesh, t.result.object_in_grasp_final.inverse(), t.result.final_opening);
      t.penetration = c.penetration();
      t.gap = c.gap();
    }
    bar.add();
  });
  bar.finish();
  if (opt.trace_grasp >= 0 && static_cast<std::size_t>(opt.trace_grasp) < n) {
    gs::sim::GraspTrialRunner traced(gripper, protocol);
    traced.setObject(geometry, 150.0, 1.0, lifted(tablePose(opt.trace_pose), opt.lift), real_mesh);
    traced.setTrace(&std::cout, 1);
    const auto r = traced.run(candidates[static_cast<std::size_t>(opt.trace_grasp)].grasp);
    std::cout << "traced: success " << r.success << " " << r.failure_reason << "\n";
  }
  row.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_trials).count();
  row.ms_per_trial = 1000.0 * row.wall * opt.jobs / std::max<std::size_t>(trials.size(), 1);

  const double pen = protocol.real_mesh_penetration > 0 ? protocol.real_mesh_penetration : 0.0015;
  const double gap = protocol.real_mesh_gap > 0 ? protocol.real_mesh_gap : 0.002;
  for (std::size_t i = 0; i < n; ++i) {
    const bool thin = candidates[i].width < opt.thin;
    std::size_t s = 0, h = 0;
    for (std::size_t k = 0; k < k_poses; ++k) {
      const Trial& t = trials[i * k_poses + k];
      s += t.result.success ? 1 : 0;
      h += t.held_by_pieces ? 1 : 0;
      row.held += t.held_by_pieces ? 1 : 0;
      row.penetrating += (t.held_by_pieces && t.penetration > pen) ? 1 : 0;
      row.off_surface += (t.held_by_pieces && t.gap > gap) ? 1 : 0;
      row.rejected += t.result.rejected_by_real_mesh ? 1 : 0;
      if (csv) {
        *csv << row.name << ',' << i << ',' << k << ',' << candidates[i].width << ',' << thin << ','
             << t.result.success << ',' << t.held_by_pieces << ',' << t.result.rejected_by_real_mesh
             << ',' << t.penetration << ',' << t.gap << ',' << t.result.final_opening << ",\""
             << t.result.failure_reason << "\"\n";
      }
    }
    const bool same = s == 0 || s == k_poses;
    const bool same_pieces = h == 0 || h == k_poses;
    row.trials += k_poses, row.successes += s, row.repeatable += same ? 1 : 0;
    row.repeatable_pieces += same_pieces ? 1 : 0;
    if (thin) {
      row.thin += 1, row.thin_trials += k_poses, row.thin_successes += s;
      row.thin_repeatable += same ? 1 : 0;
      row.thin_repeatable_pieces += same_pieces ? 1 : 0;
      row.thin_held += h;
    }
  }
  return row;
}

/// "a → b": by the convex pieces alone → with the real-mesh checks.
void printTable(const std::vector<Row>& rows, const Row& all) {
  std::cout << "| mesh | grasps | success % | repeatable % | thin grasps | thin success % | "
               "thin repeatable % | held by pieces | finger inside mesh | pad off surface | "
               "pieces / mesh volume | hulls | ms / trial |\n"
               "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto line = [](const Row& r, bool total) {
    const std::string to = " → ";
    std::cout << "| " << r.name << " | " << r.grasps << " | " << pct(r.held, r.trials) << to
              << pct(r.successes, r.trials) << " | " << pct(r.repeatable_pieces, r.grasps) << to
              << pct(r.repeatable, r.grasps) << " | " << r.thin << " | "
              << pct(r.thin_held, r.thin_trials) << to << pct(r.thin_successes, r.thin_trials)
              << " | " << pct(r.thin_repeatable_pieces, r.thin) << to
              << pct(r.thin_repeatable, r.thin) << " | " << r.held << " | " << r.penetrating
              << " | " << r.off_surface << " | " << (total ? "-" : fmt(r.pieces_volume_ratio, 3))
              << " | " << (total ? "-" : std::to_string(r.hulls)) << " | " << fmt(r.ms_per_trial, 1)
              << " |\n";
  };
  for (const auto& r : rows) line(r, false);
  line(all, true);
}

void writeSummary(const std::string& path, const std::vector<Row>& rows, const Row& all) {
  std::ofstream out(path);
  out << "mesh,grasps,trials,successes,repeatable,thin,thin_trials,thin_successes,"
         "thin_repeatable,held_by_pieces,repeatable_pieces,thin_held_by_pieces,"
         "thin_repeatable_pieces,finger_inside_mesh,pad_off_surface,rejected,"
         "pieces_volume_ratio,hulls,ms_per_trial\n";
  auto line = [&](const Row& r) {
    out << r.name << ',' << r.grasps << ',' << r.trials << ',' << r.successes << ',' << r.repeatable
        << ',' << r.thin << ',' << r.thin_trials << ',' << r.thin_successes << ','
        << r.thin_repeatable << ',' << r.held << ',' << r.repeatable_pieces << ',' << r.thin_held
        << ',' << r.thin_repeatable_pieces << ',' << r.penetrating << ',' << r.off_surface << ','
        << r.rejected << ',' << r.pieces_volume_ratio << ',' << r.hulls << ',' << r.ms_per_trial
        << '\n';
  };
  for (const auto& r : rows) line(r);
  line(all);
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (const auto exit = parseArgs(argc, argv, opt)) return *exit;
  try {
    if (opt.urdf_dir.empty()) opt.urdf_dir = gs::paths::packagePath("urdf");
    const gs::core::GripperModel gripper = gs::core::GripperModel::load(opt.gripper, opt.urdf_dir);
    gs::sim::TrialProtocol protocol = opt.protocol.empty()
                                          ? gs::sim::TrialProtocol::defaults()
                                          : gs::sim::TrialProtocol::fromYaml(opt.protocol);
    if (!opt.cache_dir.empty()) protocol.shapes.cache_dir = opt.cache_dir;
    if (opt.no_real_mesh_check) protocol.real_mesh_penetration = protocol.real_mesh_gap = 0.0;
    // The object rests on the table, as the dataset labels are made (GraspEvaluator).
    protocol.with_table = !opt.no_table;
    protocol.table_normal = Eigen::Vector3d::UnitZ();
    protocol.table_offset = 0.0;

    std::ofstream csv;
    if (!opt.csv.empty()) {
      csv.open(opt.csv);
      csv << "mesh,grasp,pose,width,thin,success,held_by_pieces,rejected_by_real_mesh,"
             "penetration,gap,final_opening,reason\n";
    }
    std::vector<Row> rows;
    Row all;
    all.name = "all";
    for (const auto& path : opt.meshes) {
      rows.push_back(evaluateMesh(opt, path, gripper, protocol, csv.is_open() ? &csv : nullptr));
      all.add(rows.back());
    }
    all.ms_per_trial = 1000.0 * all.wall * opt.jobs / std::max<std::size_t>(all.trials, 1);
    printTable(rows, all);
    std::cout << "repeatable=" << fmt(share(all.repeatable, all.grasps), 4)
              << " repeatable_pieces=" << fmt(share(all.repeatable_pieces, all.grasps), 4)
              << " thin_repeatable=" << fmt(share(all.thin_repeatable, all.thin), 4)
              << " success=" << fmt(share(all.successes, all.trials), 4)
              << " inside=" << all.penetrating << " off_surface=" << all.off_surface
              << " rejected=" << all.rejected << "\n";
    if (!opt.summary.empty()) writeSummary(opt.summary, rows, all);
  } catch (const std::exception& e) {
    std::cerr << "evaluate_trials: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
