// Time per figure of the report plots, for the shapes the project writes: a trainer's loss
// curves (rewritten every few epochs), the declutter / generator bar charts, dataset
// histograms and a large scatter. Prints a table: median wall time per plot over the runs, and
// the CPU time per plot of this process plus its children (the plotting program, if any),
// which a busy machine inflates less than the wall time.
//
//   bench_plot [runs=7] [out_dir=/tmp/graspldm_bench_plot]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "graspldm_ros/report/plot.h"

namespace rp = graspldm_ros::report;

namespace {

double cpuSeconds() {
  double total = 0.0;
  for (int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
    rusage u{};
    getrusage(who, &u);
    total +=
        u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  }
  return total;
}

std::vector<rp::Series> losses(int terms, int steps) {
  std::vector<rp::Series> series(terms);
  for (int k = 0; k < terms; ++k) {
    series[k].label = "term " + std::to_string(k);
    for (int i = 0; i < steps; ++i) {
      series[k].x.push_back(i);
      series[k].y.push_back((k + 1) * std::exp(-i / (steps / 4.0)) * (1.0 + 0.1 * (i % 7)));
    }
  }
  return series;
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 7;
  const std::filesystem::path dir = argc > 2 ? argv[2] : "/tmp/graspldm_bench_plot";

  rp::PlotOptions curve;
  curve.title = "training loss";
  curve.x_label = "step";
  curve.y_label = "loss";
  curve.log_y = true;
  curve.smooth = 25;
  const auto one = losses(1, 2000), three = losses(3, 20000);

  rp::Series cloud{"pred", {}, {}};
  for (int i = 0; i < 5000; ++i) {
    cloud.x.push_back((i % 101) / 100.0);
    cloud.y.push_back((i % 97) / 96.0);
  }
  rp::PlotOptions scatter;
  scatter.x_label = "analytic";
  scatter.y_label = "predicted";

  const std::vector<std::string> columns = {"packed GSR", "packed DR", "pile GSR", "pile DR"};
  const std::vector<std::vector<double>> means = {
      {91, 80, 85, 70}, {88, 77, 80, 66}, {70, 60, 65, 50}};
  const std::vector<std::vector<double>> spread = {
      {1.2, 2.0, 1.5, 3.1}, {2.2, 1.0, 0.5, 2.1}, {3, 2, 1, 4}};
  rp::PlotOptions bars;
  bars.title = "Clutter removal (GSR / DR, %)";
  bars.y_label = "%";
  bars.y_min = 0.0;
  bars.y_max = 100.0;
  std::vector<std::string> objects;
  std::vector<double> accuracy;
  for (int i = 0; i < 60; ++i) {
    objects.push_back("object_with_a_long_name_" + std::to_string(i));
    accuracy.push_back((i % 10) / 10.0);
  }

  rp::Series a{"a", {}, {}}, b{"b", {}, {}};
  for (int i = 0; i < 20000; ++i) {
    a.y.push_back((i % 1000) / 1000.0);
    b.y.push_back(0.5 + (i % 100) / 1000.0);
  }
  rp::PlotOptions hist;
  hist.x_label = "quality";

  struct Case {
    std::string name;
    std::function<void(const std::string&)> draw;
  };
  const std::vector<Case> cases = {
      {"line: 1 x 2k steps, log, smooth",
       [&](const std::string& p) { rp::saveLinePlot(p, one, curve); }},
      {"line: 3 x 20k steps, log, smooth",
       [&](const std::string& p) { rp::saveLinePlot(p, three, curve); }},
      {"scatter: 5k points + diagonal",
       [&](const std::string& p) { rp::saveScatterPlot(p, {cloud}, scatter, true); }},
      {"bars: 4 x 3 groups, error bars",
       [&](const std::string& p) {
         rp::saveBarChart(p, columns, means, {"ldm (dex)", "ldm (none)", "gpd"}, bars, spread);
       }},
      {"bars: 60 long labels",
       [&](const std::string& p) { rp::saveBarChart(p, objects, {accuracy}, {}, bars); }},
      {"histogram: 2 x 20k values, 40 bins",
       [&](const std::string& p) {
         rp::saveHistogram(p, {a, b}, 40, hist);
       }},
  };

  std::printf("%-38s %12s %12s\n", "plot", "wall ms", "cpu ms");
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const std::string path = (dir / ("case" + std::to_string(c) + ".png")).string();
    cases[c].draw(path);  // warm-up: page cache, fonts, folders
    std::vector<double> wall;
    const double cpu0 = cpuSeconds();
    for (int r = 0; r < runs; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      cases[c].draw(path);
      wall.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(wall.begin(), wall.end());
    std::printf("%-38s %12.1f %12.1f\n", cases[c].name.c_str(), wall[wall.size() / 2],
                1000.0 * (cpuSeconds() - cpu0) / runs);
  }
  std::printf("(median of %d runs; PNGs in %s)\n", runs, dir.c_str());
  return 0;
}
