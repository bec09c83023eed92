// Plots columns of any CSV log (training losses, dataset statistics) as a PNG line plot:
//   plot_csv --csv FILE --x COLUMN --y COL1,COL2,... --out PNG [--title T] [--log-y] [--smooth N]
//            [--width W] [--height H]
// Without --x the row number is used. --y may be repeated; a value that is exactly a column
// name is taken whole (for names that contain a comma).
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/report/csv.h"
#include "graspldm_ros/report/plot.h"

namespace rp = graspldm_ros::report;
namespace cli = graspldm_ros::core::cli;

namespace {

std::vector<std::string> splitComma(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    if (!part.empty()) parts.push_back(part);
  }
  return parts;
}

}  // namespace

int main(int argc, char** argv) {
  std::string csv, x_column, out;
  std::vector<std::string> y_args;
  rp::PlotOptions options;
  cli::Parser cli(
      "plot_csv",
      "Plots columns of a CSV log (training losses, dataset statistics) as a PNG line plot.");
  cli.add("--csv", csv, "CSV file with a header row", "FILE").required();
  cli.add("--x", x_column, "x column (the row number when empty)", "COLUMN");
  cli.add("--y", y_args,
          "y columns, comma-separated; a value that is exactly a column name is taken whole",
          "COL1,COL2,...")
      .required();
  cli.out(out, "PNG file written").valueName("PNG").required();
  cli.add("--title", options.title, "plot title (the CSV file name when empty)", "T");
  cli.flag("--log-y", options.log_y, "logarithmic y axis");
  cli.add("--smooth", options.smooth, "moving average over N rows", 1);
  cli.add("--width", options.width, "image width (pixels)", 1);
  cli.add("--height", options.height, "image height (pixels)", 1);
  if (const auto exit = cli.parse(argc, argv)) return *exit;

  try {
    const rp::CsvTable table = rp::readCsv(csv);
    std::vector<std::string> names;
    for (const auto& arg : y_args) {
      bool whole = false;
      for (const auto& h : table.header) whole = whole || h == arg;
      if (whole) {
        names.push_back(arg);
      } else {
        for (const auto& part : splitComma(arg)) names.push_back(part);
      }
    }
    if (names.empty()) throw std::invalid_argument("--y names no column");
    std::vector<double> x;
    if (x_column.empty()) {
      for (std::size_t i = 0; i < table.rows.size(); ++i) x.push_back(static_cast<double>(i));
      options.x_label = "row";
    } else {
      x = table.numbers(x_column);
      options.x_label = x_column;
    }
    std::vector<rp::Series> series;
    for (const auto& name : names) series.push_back({name, x, table.numbers(name)});
    if (names.size() == 1) options.y_label = names.front();
    if (options.title.empty()) options.title = std::filesystem::path(csv).filename().string();
    rp::saveLinePlot(out, series, options);
    std::cout << "wrote " << out << " (" << table.rows.size() << " rows, " << names.size()
              << " series)\n";
  } catch (const std::exception& e) {
    std::cerr << "plot_csv: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
