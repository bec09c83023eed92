// stats/ of a generated dataset: per-object and per-family tables and histograms, computed from
// the files themselves (so a resumed or partly failed run reports what is really on disk).
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>

#include "dataset_generator.h"
#include "graspldm_ros/report/csv.h"
#include "graspldm_ros/report/plot.h"

namespace graspldm_ros::data {
namespace {

namespace fs = std::filesystem;

double meanFinite(const std::vector<double>& values) {
  double sum = 0.0;
  std::size_t n = 0;
  for (double v : values) {
    if (std::isfinite(v)) {
      sum += v;
      ++n;
    }
  }
  return n ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

const std::vector<double>* columnOrNull(const AcronymGrasps& g, const char* group,
                                        const char* name) {
  return g.hasQuality(group, name) ? &g.quality(group, name).values : nullptr;
}

struct FamilyTotals {
  std::size_t objects = 0, grasps = 0, successes = 0, collisions = 0;
  double rate_sum = 0.0;
};

}  // namespace

void DatasetGenerator::writeStats() const { writeDatasetStats(out_dir_); }

void writeDatasetStats(const std::string& dataset_dir) {
  const DatasetManifest manifest = DatasetManifest::read(dataset_dir);
  const fs::path dir = fs::path(dataset_dir) / "stats";
  report::CsvWriter objects_csv(
      (dir / "objects.csv").string(),
      {"name", "family", "split", "grasps", "successes", "success_rate", "collisions",
       "collision_free_success_rate", "force_closure_rate", "antipodal_rate", "mean_epsilon",
       "mean_volume", "mean_distance_to_center", "mean_contact_width", "views",
       "mean_view_points"});
  std::map<std::string, FamilyTotals> families;
  std::vector<double> rates, epsilon, volume, distance, contact_width;
  std::vector<std::string> names;

  for (const ManifestEntry& e : manifest.objects) {
    const DatasetObject object = readDatasetObject((fs::path(dataset_dir) / e.grasp_file).string());
    const AcronymGrasps& g = object.grasps;
    const std::size_t n = g.size();
    const std::size_t successes = g.successes(kBulletGroup);
    std::size_t collisions = 0;
    if (const auto* free = columnOrNull(g, kBulletGroup, "collision_free")) {
      for (double v : *free) collisions += v == 0.0 ? 1 : 0;
    }
    const auto rate = [&](const char* group, const char* name) {
      const auto* c = columnOrNull(g, group, name);
      return c ? meanFinite(*c) : std::numeric_limits<double>::quiet_NaN();
    };
    const auto append = [&](std::vector<double>& all, const char* name) {
      if (const auto* c = columnOrNull(g, kAnalyticGroup, name)) {
        for (double v : *c) {
          if (std::isfinite(v)) all.push_back(v);
        }
      }
    };
    // Epsilon and volume are 0 for every grasp without force closure; the histograms show the
    // grasps that have a value worth looking at.
    if (const auto* fc = columnOrNull(g, kAnalyticGroup, "force_closure")) {
      const auto* eps = columnOrNull(g, kAnalyticGroup, "epsilon");
      const auto* vol = columnOrNull(g, kAnalyticGroup, "volume");
      for (std::size_t i = 0; i < n; ++i) {
        if ((*fc)[i] != 1.0) continue;
        if (eps) epsilon.push_back((*eps)[i]);
        if (vol) volume.push_back((*vol)[i]);
      }
    }
    append(distance, "distance_to_center");
    append(contact_width, "contact_width");
    double points = 0.0;
    for (const PartialView& v : object.views) points += static_cast<double>(v.points.cols());
    const double success_rate = n ? static_cast<double>(successes) / static_cast<double>(n) : 0.0;
    const double free_rate =
        n > collisions ? static_cast<double>(successes) / static_cast<double>(n - collisions) : 0.0;
    objects_csv.row(std::vector<std::string>{
        e.name, e.family, e.split, std::to_string(n), std::to_string(successes),
        report::formatNumber(success_rate), std::to_string(collisions),
        report::formatNumber(free_rate),
        report::formatNumber(rate(kAnalyticGroup, "force_closure")),
        report::formatNumber(rate(kAnalyticGroup, "antipodal")),
        report::formatNumber(rate(kAnalyticGroup, "epsilon")),
        report::formatNumber(rate(kAnalyticGroup, "volume")),
        report::formatNumber(rate(kAnalyticGroup, "distance_to_center")),
        report::formatNumber(rate(kAnalyticGroup, "contact_width")),
        std::to_string(object.views.size()),
        report::formatNumber(object.views.empty() ? 0.0 : points / object.views.size())});
    FamilyTotals& f = families[e.family];
    ++f.objects;
    f.grasps += n;
    f.successes += successes;
    f.collisions += collisions;
    f.rate_sum += success_rate;
    rates.push_back(success_rate);
    names.push_back(e.name);
  }

  report::CsvWriter families_csv((dir / "families.csv").string(),
                                 {"family", "objects", "grasps", "successes", "success_rate",
                                  "mean_object_success_rate", "collision_rate"});
  std::vector<std::string> family_names;
  std::vector<double> family_rates;
  for (const auto& [name, f] : families) {
    const double rate = f.grasps ? static_cast<double>(f.successes) / f.grasps : 0.0;
    families_csv.row(std::vector<std::string>{
        name, std::to_string(f.objects), std::to_string(f.grasps), std::to_string(f.successes),
        report::formatNumber(rate), report::formatNumber(f.rate_sum / f.objects),
        report::formatNumber(f.grasps ? static_cast<double>(f.collisions) / f.grasps : 0.0)});
    family_names.push_back(name);
    family_rates.push_back(rate);
  }
  if (manifest.objects.empty()) return;

  const auto histogram = [&](const char* file, const std::vector<double>& values,
                             const std::string& title, const std::string& x_label) {
    report::PlotOptions o;
    o.title = title;
    o.x_label = x_label;
    o.y_label = "count";
    report::Series s;
    s.label = x_label;
    s.y = values;
    report::saveHistogram((dir / file).string(), {s}, 40, o);
  };
  const std::string suffix = " (" + std::to_string(manifest.objects.size()) + " objects)";
  histogram("success_rate.png", rates, "Bullet success rate per object" + suffix, "success rate");
  histogram("epsilon.png", epsilon, "Ferrari-Canny epsilon, force-closure grasps", "epsilon");
  histogram("volume.png", volume, "Grasp wrench space volume, force-closure grasps", "volume");
  histogram("distance_to_center.png", distance, "Distance from the COM to the grasp axis",
            "distance to center (m)");
  histogram("contact_width.png", contact_width, "Pad distance at contact", "contact width (m)");
  report::PlotOptions bars;
  bars.title = "Bullet success rate per family";
  bars.y_label = "success rate";
  bars.y_min = 0.0;
  bars.y_max = 1.0;
  report::saveBarChart((dir / "families.png").string(), family_names, {family_rates},
                       {"success rate"}, bars);
}

}  // namespace graspldm_ros::data
