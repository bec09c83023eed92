// evaluate_acronym: re-labels every grasp of an ACRONYM file with the Bullet grasp trial (and,
// with --out, the analytic metrics and the FCL pre-grasp check under grasps/qualities/analytic)
// (sim::GraspTrialRunner) and compares the labels with FleX's.
//
//   evaluate_acronym FILE.h5 --mesh-root DIR [--out OUT.h5] [--jobs N] [--protocol YAML]
//                    [--limit N] [--offset N] [--gripper panda] [--urdf-dir DIR]
//                    [--cache-dir DIR] [--csv PER_GRASP.csv] [--quiet]
//
// - Each worker thread has its own runner (own Bullet world per trial); results are stored by
//   grasp index, so every output is identical for any --jobs.
// - --out writes a copy of the file (data::writeAcronym) with grasps/qualities/bullet/
//   {object_in_gripper (int64), object_motion_during_{closing,shaking}_{linear,angular}}.
//   With --offset / --limit only the evaluated range of grasps is written (every column sliced).
// - Prints the 2×2 confusion matrix against grasps/qualities/flex/object_in_gripper (when the
//   file has it) and a final line "agreement=… precision=… recall=…" (success class), and writes
//   them to metrics.json beside --out (or in the current directory).
// - Progress: a rate line (grasps/s, ETA) on stderr about twice a second.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "graspldm_ros/core/cli_numbers.h"
#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/data/acronym_file.h"
#include "graspldm_ros/evaluator/grasp_evaluator.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/sim/collision_shapes.h"
#include "graspldm_ros/sim/grasp_trial.h"

namespace {

namespace gs = graspldm_ros;
namespace cli = graspldm_ros::core::cli;

struct Options {
  std::string file, mesh_root, out, protocol, gripper = "panda";
  std::string urdf_dir;  // "" = the package's urdf/ (graspldm_ros/core/package_paths.h)
  std::string cache_dir, csv;
  int jobs = 1;
  long limit = -1, offset = 0;
  bool quiet = false;
};

void usage(std::ostream& os) {
  os << "usage: evaluate_acronym FILE.h5 --mesh-root DIR [--out OUT.h5] [--jobs N]\n"
        "         [--protocol YAML] [--limit N] [--offset N] [--gripper panda]\n"
        "         [--urdf-dir DIR] [--cache-dir DIR] [--csv PER_GRASP.csv] [--quiet]\n";
}

bool parseArgs(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(std::string(name) + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      usage(std::cout);
      std::exit(0);
    } else if (a == "--mesh-root") o.mesh_root = value("--mesh-root");
    else if (a == "--out") o.out = value("--out");
    else if (a == "--jobs") o.jobs = cli::parseInt(a, value("--jobs"), 1);
    else if (a == "--protocol") o.protocol = value("--protocol");
    else if (a == "--limit") o.limit = static_cast<long>(cli::parseInteger(a, value("--limit")));
    else if (a == "--offset") o.offset = static_cast<long>(cli::parseInteger(a, value("--offset"), 0));
    else if (a == "--gripper") o.gripper = value("--gripper");
    else if (a == "--urdf-dir") o.urdf_dir = value("--urdf-dir");
    else if (a == "--cache-dir") o.cache_dir = value("--cache-dir");
    else if (a == "--csv") o.csv = value("--csv");
    else if (a == "--quiet") o.quiet = true;
    else if (!a.empty() && a[0] == '-') throw std::runtime_error("unknown option " + a);
    else if (o.file.empty()) o.file = a;
    else throw std::runtime_error("more than one input file: " + a);
  }
  if (o.file.empty()) return false;
  if (o.jobs < 1) o.jobs = 1;
  if (o.offset < 0) throw std::runtime_error("--offset must be >= 0");
  return true;
}

std::string fmt(double v, int precision = 4) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(precision);
  s << v;
  return s.str();
}

std::string jsonEscape(const std::string& in) {
  std::string out;
  for (const char c : in) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    out += c;
  }
  return out;
}

/// Copies [begin, end) of every per-grasp array.
gs::data::AcronymGrasps slice(const gs::data::AcronymGrasps& in, std::size_t begin,
                              std::size_t end) {
  gs::data::AcronymGrasps out = in;
  out.transforms.assign(in.transforms.begin() + static_cast<long>(begin),
                        in.transforms.begin() + static_cast<long>(end));
  for (auto& [group, columns] : out.qualities) {
    for (auto& [name, column] : columns) {
      column.values.assign(in.qualities.at(group).at(name).values.begin() + static_cast<long>(begin),
                           in.qualities.at(group).at(name).values.begin() + static_cast<long>(end));
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  try {
    if (!parseArgs(argc, argv, opt)) {
      usage(std::cerr);
      return 2;
    }
  } catch (const std::exception& e) {
    std::cerr << "evaluate_acronym: " << e.what() << "\n";
    usage(std::cerr);
    return 2;
  }

  try {
    const gs::data::AcronymGrasps grasps = gs::data::readAcronym(opt.file);
    const std::size_t n_all = grasps.size();
    const std::size_t begin = std::min<std::size_t>(static_cast<std::size_t>(opt.offset), n_all);
    const std::size_t end =
        opt.limit < 0 ? n_all : std::min<std::size_t>(n_all, begin + static_cast<std::size_t>(opt.limit));
    const std::size_t n = end - begin;

    if (opt.urdf_dir.empty()) opt.urdf_dir = gs::paths::packagePath("urdf");
    const gs::core::GripperModel gripper = gs::core::GripperModel::load(opt.gripper, opt.urdf_dir);
    gs::sim::TrialProtocol protocol = opt.protocol.empty()
                                          ? gs::sim::TrialProtocol::defaults()
                                          : gs::sim::TrialProtocol::fromYaml(opt.protocol);
    if (!opt.cache_dir.empty()) protocol.shapes.cache_dir = opt.cache_dir;

    const std::string mesh_path = grasps.object.meshPath(opt.mesh_root);
    const auto t_load = std::chrono::steady_clock::now();
    const gs::core::Mesh mesh = gs::core::Mesh::load(mesh_path, grasps.object.scale);
    const auto geometry = gs::sim::objectGeometry(mesh, protocol.shapes);
    const double t_geometry =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count();
    // ACRONYM grasps are executed from the fully open configuration stored in the file.
    const double width = gripper.clampOpening(
        2.0 * (grasps.gripper_configuration.empty() ? 0.5 * gripper.maxOpening()
                                                    : grasps.gripper_configuration.front()));
    std::cerr << "object: " << mesh_path << " (" << mesh.numTriangles() << " triangles, scale "
              << grasps.object.scale << ", density " << grasps.object.density << ", friction "
              << grasps.object.friction << ")\n"
              << "collision geometry: " << geometry->describe() << " [" << fmt(t_geometry, 2)
              << " s]\n"
              << "grasps " << begin << ".." << end << " of " << n_all << ", width " << width
              << " m, " << opt.jobs << " job(s), protocol "
              << (opt.protocol.empty() ? "(built-in defaults)" : opt.protocol) << " ("
              << protocol.duration() << " s simulated per trial)\n";

    std::vector<gs::sim::TrialResult> results(n);
    std::atomic<std::size_t> next{0}, done{0};
    std::mutex error_mutex;
    std::string worker_error;
    auto worker = [&]() {
      std::unique_ptr<gs::sim::GraspTrialRunner> runner;
      try {
        runner = std::make_unique<gs::sim::GraspTrialRunner>(gripper, protocol);
        runner->setObject(geometry, grasps.object.density, grasps.object.friction);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        worker_error = e.what();
      }
      for (;;) {
        const std::size_t i = next.fetch_add(1);
        if (i >= n) break;
        gs::core::Grasp g;
        try {
          g.pose = gs::core::isometryFromMatrix(grasps.transforms[begin + i]);
        } catch (const std::exception& e) {
          results[i].valid = false;
          results[i].failure_reason = std::string("invalid transform: ") + e.what();
          done.fetch_add(1);
          continue;
        }
        g.width = width;
        if (runner) {
          results[i] = runner->run(g);  // never throws
        } else {
          results[i].valid = false;
          results[i].failure_reason = "runner could not be set up";
        }
        done.fetch_add(1);
      }
    };
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> threads;
    for (int j = 0; j < opt.jobs; ++j) threads.emplace_back(worker);
    auto elapsed = [&]() {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    while (done.load() < n) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      if (opt.quiet) continue;
      const double t = elapsed();
      const std::size_t d = done.load();
      const double rate = t > 0 ? static_cast<double>(d) / t : 0.0;
      std::cerr << "\r[" << d << "/" << n << "] " << fmt(rate, 1) << " grasps/s, ETA "
                << fmt(rate > 0 ? static_cast<double>(n - d) / rate : 0.0, 0) << " s   "
                << std::flush;
    }
    for (auto& t : threads) t.join();
    if (!worker_error.empty()) throw std::runtime_error("trial runner: " + worker_error);
    const double wall = elapsed();
    if (!opt.quiet) std::cerr << "\n";
    std::cerr << n << " trials in " << fmt(wall, 2) << " s: " << fmt(n / std::max(wall, 1e-9), 1)
              << " grasps/s with " << opt.jobs << " job(s), "
              << fmt(1000.0 * wall * opt.jobs / std::max<std::size_t>(n, 1), 2)
              << " ms per trial per job\n";

    // ---- labels into the file ----
    gs::data::QualityGroup bullet;
    auto& oig = bullet[gs::data::kObjectInGripper];
    oig.is_integer = true;
    auto& mcl = bullet["object_motion_during_closing_linear"];
    auto& mca = bullet["object_motion_during_closing_angular"];
    auto& msl = bullet["object_motion_during_shaking_linear"];
    auto& msa = bullet["object_motion_during_shaking_angular"];
    std::size_t invalid = 0, initial_contacts = 0;
    for (const auto& r : results) {
      oig.values.push_back(r.success ? 1.0 : 0.0);
      mcl.values.push_back(r.motion_closing_linear);
      mca.values.push_back(r.motion_closing_angular);
      msl.values.push_back(r.motion_shaking_linear);
      msa.values.push_back(r.motion_shaking_angular);
      invalid += r.valid ? 0 : 1;
      initial_contacts += r.initial_contact ? 1 : 0;
    }
    std::cout << "bullet successes: " << static_cast<std::size_t>(
                     std::count(oig.values.begin(), oig.values.end(), 1.0))
              << " / " << n << " (" << initial_contacts << " with initial contact, " << invalid
              << " invalid)\n";

    // ---- comparison with FleX ----
    const bool have_flex = grasps.hasQuality("flex", gs::data::kObjectInGripper);
    long tp = 0, fp = 0, fn = 0, tn = 0;
    long ic_flex_pos = 0;
    if (have_flex) {
      const auto& flex = grasps.quality("flex", gs::data::kObjectInGripper).values;
      for (std::size_t i = 0; i < n; ++i) {
        const bool f = flex[begin + i] == 1.0;
        const bool b = results[i].success;
        if (b && f) ++tp;
        else if (b && !f) ++fp;
        else if (!b && f) ++fn;
        else ++tn;
        if (results[i].initial_contact && f) ++ic_flex_pos;
      }
    }
    const double agreement = n ? static_cast<double>(tp + tn) / static_cast<double>(n) : 0.0;
    const double precision = (tp + fp) ? static_cast<double>(tp) / static_cast<double>(tp + fp) : 0.0;
    const double recall = (tp + fn) ? static_cast<double>(tp) / static_cast<double>(tp + fn) : 0.0;
    if (have_flex) {
      std::cout << "confusion (rows: flex, columns: bullet)\n"
                << "              bullet=1  bullet=0\n"
                << "  flex=1   " << std::setw(10) << tp << std::setw(10) << fn << "\n"
                << "  flex=0   " << std::setw(10) << fp << std::setw(10) << tn << "\n"
                << "initial contact on " << ic_flex_pos << " flex successes\n";
      std::cout << "agreement=" << fmt(agreement) << " precision=" << fmt(precision)
                << " recall=" << fmt(recall) << "\n";
    } else {
      std::cout << "no grasps/qualities/flex/object_in_gripper in the file: no comparison\n";
    }

    if (!opt.csv.empty()) {
      std::ofstream csv(opt.csv);
      csv << "index,flex,bullet,valid,initial_contact,initial_penetration,final_opening,"
             "contact_left,contact_right,closing_linear,closing_angular,shaking_linear,"
             "shaking_angular,steps,com_x,com_y,com_z,contacts,reason\n";
      const auto* flex = have_flex ? &grasps.quality("flex", gs::data::kObjectInGripper).values
                                   : nullptr;
      for (std::size_t i = 0; i < n; ++i) {
        const auto& r = results[i];
        csv << begin + i << ',' << (flex ? static_cast<int>((*flex)[begin + i]) : -1) << ','
            << r.success << ',' << r.valid << ',' << r.initial_contact << ','
            << r.initial_penetration << ',' << r.final_opening << ',' << r.contact_left << ','
            << r.contact_right << ',' << r.motion_closing_linear << ',' << r.motion_closing_angular
            << ',' << r.motion_shaking_linear << ',' << r.motion_shaking_angular << ',' << r.steps
            << ',' << r.com_in_tcp_closed.x() << ',' << r.com_in_tcp_closed.y() << ','
            << r.com_in_tcp_closed.z() << ',' << r.pad_contacts_closed << ",\"" << r.failure_reason
            << "\"\n";
      }
    }

    if (!opt.out.empty()) {
      gs::data::AcronymGrasps out = (begin == 0 && end == n_all) ? grasps : slice(grasps, begin, end);
      out.qualities["bullet"] = bullet;
      // Analytic quality and the FCL pre-grasp check, computed as the evaluator node does.
      {
        gs::evaluator::EvaluatorConfig config;
        config.protocol = protocol;
        config.threads = std::max(1, opt.jobs);
        gs::evaluator::GraspEvaluator analytic(gripper, config);
        const auto object = analytic.addObject(mesh_path, mesh);
        std::vector<gs::core::Grasp> subset(n);
        for (std::size_t i = 0; i < n; ++i) {
          try {
            subset[i].pose = gs::core::isometryFromMatrix(grasps.transforms[begin + i]);
            subset[i].width = width;
          } catch (const std::exception&) {
            subset[i].width = std::nan("");  // reported invalid, columns get NaN
          }
        }
        gs::evaluator::EvaluationRequest request;
        request.run_physics = false;
        const auto evaluations = analytic.evaluate(*object, subset, request);
        auto& group = out.qualities["analytic"];
        auto column = [&](const char* name, bool is_integer, auto value) {
          gs::data::QualityColumn& c = group[name];
          c.is_integer = is_integer;
          c.values.resize(n);
          for (std::size_t i = 0; i < n; ++i) {
            const auto& e = evaluations[i];
            c.values[i] = e.valid ? value(e) : (is_integer ? 0.0 : std::nan(""));
          }
        };
        using Eval = gs::evaluator::GraspEvaluation;
        column("epsilon", false, [](const Eval& e) { return e.epsilon; });
        column("volume", false, [](const Eval& e) { return e.volume; });
        column("distance_to_center", false, [](const Eval& e) { return e.distance_to_center; });
        column("force_closure", true, [](const Eval& e) { return e.force_closure ? 1.0 : 0.0; });
        column("antipodal", true, [](const Eval& e) { return e.antipodal ? 1.0 : 0.0; });
        column("contacts_found", true, [](const Eval& e) { return e.contacts_found ? 1.0 : 0.0; });
        column("collision_free", true, [](const Eval& e) { return e.collision_free ? 1.0 : 0.0; });
      }
      gs::data::writeAcronym(opt.out, out);
      std::cerr << "wrote " << opt.out << "\n";
    }

    // ---- metrics.json ----
    std::filesystem::path metrics_path = "metrics.json";
    if (!opt.out.empty()) {
      const auto parent = std::filesystem::path(opt.out).parent_path();
      metrics_path = parent.empty() ? std::filesystem::path("metrics.json") : parent / "metrics.json";
    }
    std::ofstream js(metrics_path);
    js << "{\n"
       << "  \"file\": \"" << jsonEscape(opt.file) << "\",\n"
       << "  \"protocol\": \""
       << jsonEscape(opt.protocol.empty() ? "(built-in defaults)" : opt.protocol) << "\",\n"
       << "  \"gripper\": \"" << jsonEscape(gripper.name()) << "\",\n"
       << "  \"grasps\": " << n << ",\n"
       << "  \"offset\": " << begin << ",\n"
       << "  \"bullet_successes\": " << static_cast<std::size_t>(std::count(oig.values.begin(), oig.values.end(), 1.0)) << ",\n"
       << "  \"initial_contacts\": " << initial_contacts << ",\n"
       << "  \"invalid\": " << invalid << ",\n"
       << "  \"has_flex\": " << (have_flex ? "true" : "false") << ",\n"
       << "  \"confusion\": {\"tp\": " << tp << ", \"fp\": " << fp << ", \"fn\": " << fn
       << ", \"tn\": " << tn << "},\n"
       << "  \"agreement\": " << fmt(agreement, 6) << ",\n"
       << "  \"precision\": " << fmt(precision, 6) << ",\n"
       << "  \"recall\": " << fmt(recall, 6) << ",\n"
       << "  \"jobs\": " << opt.jobs << ",\n"
       << "  \"wall_s\": " << fmt(wall, 3) << ",\n"
       << "  \"grasps_per_s\": " << fmt(n / std::max(wall, 1e-9), 2) << "\n"
       << "}\n";
    std::cerr << "wrote " << metrics_path.string() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "evaluate_acronym: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
