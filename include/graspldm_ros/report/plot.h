// PNG plots for the project's reports (training curves, dataset statistics, evaluation
// reports, declutter results), drawn by gnuplot (Debian package gnuplot-nox, pngcairo
// terminal) run as a child process per figure, with the data piped in; no temporary files.
//
// Every function writes one PNG, creating missing parent folders, and throws std::runtime_error
// naming the file if it cannot be written (gnuplot missing or failing: its message is in the
// error). Non-finite values are skipped (a curve with a NaN gap is drawn as two pieces), and so
// are non-positive values on a log axis. A plot with more than one series gets a legend right of
// the plot area, where it hides no data. ROS-free.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace graspldm_ros::report {

/// One curve (line plot) or one set of points (scatter).
struct Series {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;  ///< same length as x
};

struct PlotOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  int width = 900;                                   ///< px
  int height = 560;                                  ///< px
  bool log_y = false;                                ///< log10 y axis (non-positive values skipped)
  std::optional<double> x_min, x_max, y_min, y_max;  ///< fixed ranges; unset = from the data
  /// Line plots: moving-average window in samples drawn over the raw curve (the raw curve is
  /// drawn faint); 1 = off. Useful for noisy per-step training losses.
  int smooth = 1;
};

/// Line plot of one or more series (e.g. every loss term against the training step).
void saveLinePlot(const std::string& png_path, const std::vector<Series>& series,
                  const PlotOptions& options = {});

/// Scatter plot (e.g. predicted vs analytic quality); with `diagonal` the line y = x is drawn.
void saveScatterPlot(const std::string& png_path, const std::vector<Series>& series,
                     const PlotOptions& options = {}, bool diagonal = false);

/// Bar chart with one bar per label (e.g. per-object accuracy). With several groups, bars of
/// the same label are drawn side by side, one colour per group (legend from group_names).
/// `errors`, when given, has the shape of `groups`: each bar gets an error bar of ± that value
/// (e.g. the standard deviation over seeds); NaN draws none. Without (finite) error bars, a chart
/// of at most 24 bars has each value written over its bar.
void saveBarChart(const std::string& png_path, const std::vector<std::string>& labels,
                  const std::vector<std::vector<double>>& groups,
                  const std::vector<std::string>& group_names, const PlotOptions& options = {},
                  const std::vector<std::vector<double>>& errors = {});

/// Histogram of `values` with `bins` equal bins over [min, max] of the data (or the fixed
/// x range); several series are overlaid as outlines.
void saveHistogram(const std::string& png_path, const std::vector<Series>& series_values_in_y,
                   int bins, const PlotOptions& options = {});

/// Centred moving average over the finite values (window in samples, clamped at the ends);
/// non-finite inputs stay NaN in the output and are not averaged in. window <= 1 copies.
std::vector<double> movingAverage(const std::vector<double>& values, int window);

}  // namespace graspldm_ros::report
