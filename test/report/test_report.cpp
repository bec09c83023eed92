// Report helpers: CSV round trips and resume, PNG plots (drawn by gnuplot) that decode with the
// requested size and ink where the data is, and the progress line's content and throttling.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "graspldm_ros/report/csv.h"
#include "graspldm_ros/report/plot.h"
#include "graspldm_ros/report/progress.h"

namespace fs = std::filesystem;
namespace rp = graspldm_ros::report;

namespace {

// A fresh folder per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() / ("graspldm_report_" + std::string(info->test_suite_name()) +
                                         "_" + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Pixels that are clearly not white/grid (gray < 200) inside `r`.
int inkIn(const cv::Mat& img, const cv::Rect& r) {
  cv::Mat gray, ink;
  cv::cvtColor(img(r & cv::Rect(0, 0, img.cols, img.rows)), gray, cv::COLOR_BGR2GRAY);
  cv::compare(gray, 200, ink, cv::CMP_LT);
  return cv::countNonZero(ink);
}

// Pixels whose colour is saturated (a data colour, not the gray axes, grid or text).
int colouredIn(const cv::Mat& img, const cv::Rect& r) {
  cv::Mat hsv, mask;
  cv::cvtColor(img(r & cv::Rect(0, 0, img.cols, img.rows)), hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(0, 80, 60), cv::Scalar(180, 255, 255), mask);
  return cv::countNonZero(mask);
}

// Pixels within a small distance of `rgb` (0xRRGGBB): one series' colour.
int pixelsOf(const cv::Mat& img, unsigned rgb) {
  const cv::Scalar c(rgb & 0xff, (rgb >> 8) & 0xff, (rgb >> 16) & 0xff);
  cv::Mat mask;
  cv::inRange(img, c - cv::Scalar(12, 12, 12), c + cv::Scalar(12, 12, 12), mask);
  return cv::countNonZero(mask);
}

// The first three colours of the plots' palette.
constexpr unsigned kBlue = 0x1f77b4, kOrange = 0xff7f0e, kGreen = 0x2ca02c;

int countLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

}  // namespace

// ---- CSV ---------------------------------------------------------------------------------------

TEST(Csv, RoundTripWithQuoting) {
  TempDir dir;
  const std::string path = dir.file("nested/deeper/log.csv");  // parents are created
  {
    rp::CsvWriter writer(path, {"name", "note", "value"});
    writer.row(std::vector<std::string>{"plain", "a,b", "1"});
    writer.row(std::vector<std::string>{"quote\"d", "line1\nline2", ""});
    writer.row(std::vector<std::string>{" spaced ", "\"", "x"});
  }
  const rp::CsvTable table = rp::readCsv(path);
  ASSERT_EQ(table.header, (std::vector<std::string>{"name", "note", "value"}));
  ASSERT_EQ(table.rows.size(), 3u);
  EXPECT_EQ(table.rows[0], (std::vector<std::string>{"plain", "a,b", "1"}));
  EXPECT_EQ(table.rows[1], (std::vector<std::string>{"quote\"d", "line1\nline2", ""}));
  EXPECT_EQ(table.rows[2], (std::vector<std::string>{" spaced ", "\"", "x"}));
  // RFC 4180 on disk: doubled quotes inside quoted fields, plain fields left alone.
  const std::string text = slurp(path);
  EXPECT_NE(text.find("plain,\"a,b\",1\n"), std::string::npos);
  EXPECT_NE(text.find("\"quote\"\"d\""), std::string::npos);
}

TEST(Csv, RowIsOnDiskBeforeTheWriterCloses) {
  TempDir dir;
  const std::string path = dir.file("live.csv");
  rp::CsvWriter writer(path, {"step", "loss"});
  writer.row(std::vector<double>{1, 0.5});
  // Still open: a reader (or a kill) sees the row already.
  const rp::CsvTable table = rp::readCsv(path);
  ASSERT_EQ(table.rows.size(), 1u);
  EXPECT_EQ(table.rows[0][1], "0.5");
}

TEST(Csv, WrongFieldCountThrows) {
  TempDir dir;
  rp::CsvWriter writer(dir.file("a.csv"), {"a", "b"});
  EXPECT_THROW(writer.row(std::vector<std::string>{"1"}), std::invalid_argument);
  EXPECT_THROW(writer.row(std::vector<double>{1, 2, 3}), std::invalid_argument);
}

TEST(Csv, AppendKeepsRowsAndWritesHeaderOnce) {
  TempDir dir;
  const std::string path = dir.file("resume.csv");
  {
    rp::CsvWriter writer(path, {"step", "loss"});
    writer.row(std::vector<double>{1, 0.9});
    writer.row(std::vector<double>{2, 0.8});
  }
  {
    rp::CsvWriter writer(path, {"step", "loss"}, true);
    writer.row(std::vector<double>{3, 0.7});
  }
  const rp::CsvTable table = rp::readCsv(path);
  ASSERT_EQ(table.rows.size(), 3u);
  EXPECT_EQ(table.numbers("step"), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(slurp(path).find("step,loss"), slurp(path).rfind("step,loss"));  // one header
}

TEST(Csv, AppendToNewOrEmptyFileWritesHeader) {
  TempDir dir;
  const std::string path = dir.file("fresh.csv");
  { rp::CsvWriter writer(path, {"a"}, true); }
  EXPECT_EQ(slurp(path), "a\n");
  std::ofstream(dir.file("empty.csv")).close();
  {
    rp::CsvWriter writer(dir.file("empty.csv"), {"a", "b"}, true);
    writer.row(std::vector<std::string>{"1", "2"});
  }
  EXPECT_EQ(slurp(dir.file("empty.csv")), "a,b\n1,2\n");
}

TEST(Csv, AppendRejectsDifferentHeaderAndLeavesFileAlone) {
  TempDir dir;
  const std::string path = dir.file("log.csv");
  {
    rp::CsvWriter writer(path, {"step", "loss"});
    writer.row(std::vector<double>{1, 0.5});
  }
  const std::string before = slurp(path);
  try {
    rp::CsvWriter writer(path, {"step", "loss", "lr"}, true);
    FAIL() << "expected a header mismatch";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("header"), std::string::npos) << e.what();
  }
  EXPECT_EQ(slurp(path), before);
}

TEST(Csv, AppendAfterKilledMidRowStartsANewLine) {
  TempDir dir;
  const std::string path = dir.file("cut.csv");
  std::ofstream(path) << "a,b\n1,2";  // no final newline
  {
    rp::CsvWriter writer(path, {"a", "b"}, true);
    writer.row(std::vector<std::string>{"3", "4"});
  }
  EXPECT_EQ(slurp(path), "a,b\n1,2\n3,4\n");
}

TEST(Csv, NumberFormatting) {
  EXPECT_EQ(rp::formatNumber(0.0), "0");
  EXPECT_EQ(rp::formatNumber(42.0), "42");
  EXPECT_EQ(rp::formatNumber(-1.5), "-1.5");
  EXPECT_EQ(rp::formatNumber(0.1), "0.1");
  EXPECT_EQ(rp::formatNumber(1.0 / 3.0), "0.333333333");  // 9 significant digits
  EXPECT_EQ(rp::formatNumber(123456789.0), "123456789");
  EXPECT_EQ(rp::formatNumber(1e-12), "1e-12");
  EXPECT_EQ(rp::formatNumber(std::nan("")), "nan");
  EXPECT_EQ(rp::formatNumber(INFINITY), "inf");
  EXPECT_EQ(rp::formatNumber(-INFINITY), "-inf");
}

TEST(Csv, NumbersColumnAndMissingValues) {
  TempDir dir;
  const std::string path = dir.file("n.csv");
  {
    rp::CsvWriter writer(path, {"x", "y"});
    writer.row(std::vector<double>{1, std::nan("")});
    writer.row(std::vector<std::string>{"2.5", ""});
    writer.row(std::vector<std::string>{"1e3", "abc"});
  }
  const rp::CsvTable table = rp::readCsv(path);
  EXPECT_EQ(table.numbers("x"), (std::vector<double>{1, 2.5, 1000}));
  for (double v : table.numbers("y")) EXPECT_TRUE(std::isnan(v));
  EXPECT_EQ(table.column("y"), 1u);
  EXPECT_THROW(table.column("z"), std::out_of_range);
}

TEST(Csv, ReaderHandlesCrlfAndRejectsRaggedRows) {
  TempDir dir;
  std::ofstream(dir.file("crlf.csv")) << "a,b\r\n\"x\r\ny\",2\r\n";
  const rp::CsvTable table = rp::readCsv(dir.file("crlf.csv"));
  ASSERT_EQ(table.rows.size(), 1u);
  EXPECT_EQ(table.rows[0][0], "x\r\ny");
  EXPECT_EQ(table.rows[0][1], "2");

  std::ofstream(dir.file("ragged.csv")) << "a,b\n1,2\n3\n";
  EXPECT_THROW(rp::readCsv(dir.file("ragged.csv")), std::runtime_error);
  EXPECT_THROW(rp::readCsv(dir.file("missing.csv")), std::runtime_error);
}

// ---- plots -------------------------------------------------------------------------------------

TEST(Plot, MovingAverageSkipsNaN) {
  const std::vector<double> v = {1, 2, 3, NAN, 5, 6};
  const auto m = rp::movingAverage(v, 3);
  ASSERT_EQ(m.size(), v.size());
  EXPECT_DOUBLE_EQ(m[0], 1.5);  // clamped at the start
  EXPECT_DOUBLE_EQ(m[1], 2.0);
  EXPECT_DOUBLE_EQ(m[2], (2 + 3 + 5) / 3.0);  // the NaN is jumped over
  EXPECT_TRUE(std::isnan(m[3]));
  EXPECT_DOUBLE_EQ(m[5], 5.5);
  EXPECT_EQ(rp::movingAverage(v, 1).size(), v.size());
}

TEST(Plot, LinePlotHasRequestedSizeAndInkAlongTheCurve) {
  TempDir dir;
  const std::string path = dir.file("plots/sub/line.png");
  rp::Series s{"loss", {}, {}};
  for (int i = 0; i <= 100; ++i) {
    s.x.push_back(i);
    s.y.push_back(i < 50 ? 0.0 : 1.0);  // a step: low on the left half, high on the right
  }
  rp::PlotOptions o;
  o.title = "training";
  o.x_label = "step";
  o.y_label = "loss";
  o.width = 640;
  o.height = 400;
  rp::saveLinePlot(path, {s}, o);
  const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 400);
  EXPECT_EQ(img.at<cv::Vec3b>(2, 2), cv::Vec3b(255, 255, 255));  // white background
  // Curve colour in the lower-left and upper-right quarters of the middle, none in the
  // upper-left: the plot area spans roughly the middle of the image.
  const int w = img.cols, h = img.rows;
  const cv::Rect upper_left(w / 5, h / 5, w / 5, h / 5);
  EXPECT_EQ(colouredIn(img, upper_left), 0);
  EXPECT_GT(colouredIn(img, cv::Rect(0, 0, w, h)), 200);
  EXPECT_GT(inkIn(img, cv::Rect(0, 0, w, 40)), 0);  // title
}

TEST(Plot, NaNBreaksTheCurveAndAllNaNStillWrites) {
  TempDir dir;
  rp::Series gap{"gap", {}, {}};
  for (int i = 0; i <= 100; ++i) {
    gap.x.push_back(i);
    gap.y.push_back(i >= 40 && i <= 60 ? NAN : 1.0);
  }
  rp::PlotOptions o;
  o.width = 500;
  o.height = 300;
  rp::saveLinePlot(dir.file("gap.png"), {gap}, o);
  const cv::Mat img = cv::imread(dir.file("gap.png"));
  ASSERT_FALSE(img.empty());
  // The horizontal curve is drawn left and right of the gap, not across it.
  EXPECT_GT(colouredIn(img, cv::Rect(0, 0, 150, 300)), 0);
  EXPECT_EQ(colouredIn(img, cv::Rect(240, 0, 30, 300)), 0);

  rp::Series nothing{"none", {0, 1, 2}, {NAN, INFINITY, NAN}};
  rp::saveLinePlot(dir.file("empty.png"), {nothing}, o);
  EXPECT_FALSE(cv::imread(dir.file("empty.png")).empty());
  rp::saveLinePlot(dir.file("noseries.png"), {}, o);
  EXPECT_FALSE(cv::imread(dir.file("noseries.png")).empty());
}

TEST(Plot, LogYSmoothingAndSeveralSeries) {
  TempDir dir;
  std::vector<rp::Series> series(3);
  for (int k = 0; k < 3; ++k) {
    series[k].label = "term " + std::to_string(k);
    for (int i = 0; i < 2000; ++i) {
      series[k].x.push_back(i);
      // Noisy decaying losses, with zeros and negatives that a log axis must skip.
      const double noise = (i % 7) * 0.1;
      series[k].y.push_back(i % 100 == 0 ? 0.0 : (k + 1) * std::exp(-i / 500.0) * (1 + noise));
    }
  }
  rp::PlotOptions o;
  o.log_y = true;
  o.smooth = 25;
  o.title = "losses";
  rp::saveLinePlot(dir.file("log.png"), series, o);
  const cv::Mat img = cv::imread(dir.file("log.png"));
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.size(), cv::Size(900, 560));
  EXPECT_GT(colouredIn(img, cv::Rect(0, 0, img.cols, img.rows)), 1000);
  // One colour per series, each clearly drawn (curve and legend swatch).
  for (unsigned c : {kBlue, kOrange, kGreen}) EXPECT_GT(pixelsOf(img, c), 300) << std::hex << c;

  // Only non-positive values on a log axis: nothing to draw, still a figure; a log axis
  // ignores a non-positive fixed end instead of failing.
  rp::Series none{"zeros", {0, 1, 2}, {0, -1, 0}};
  o.y_min = 0.0;
  rp::saveLinePlot(dir.file("log_empty.png"), {none}, o);
  const cv::Mat empty = cv::imread(dir.file("log_empty.png"));
  ASSERT_FALSE(empty.empty());
  EXPECT_EQ(pixelsOf(empty, kBlue), 0);
}

TEST(Plot, SparseCurveShowsASinglePoint) {
  TempDir dir;
  rp::Series one{"validation", {3}, {0.5}};
  rp::saveLinePlot(dir.file("one.png"), {one});
  const cv::Mat img = cv::imread(dir.file("one.png"));
  ASSERT_FALSE(img.empty());
  EXPECT_GT(pixelsOf(img, kBlue), 10);  // a marker, not an invisible zero-length line

  // In a long curve, a point between two gaps gets a marker too.
  rp::Series run{"run", {}, {}};
  for (int i = 0; i < 100; ++i) {
    run.x.push_back(i);
    run.y.push_back(i < 50 || i == 99 ? 1.0 : NAN);
  }
  rp::PlotOptions fixed;  // the same axes for both
  fixed.x_min = 0.0;
  fixed.x_max = 100.0;
  rp::saveLinePlot(dir.file("with_lone.png"), {run}, fixed);
  run.y[99] = NAN;
  rp::saveLinePlot(dir.file("without.png"), {run}, fixed);
  const cv::Mat with_lone = cv::imread(dir.file("with_lone.png")),
                without = cv::imread(dir.file("without.png"));
  ASSERT_FALSE(with_lone.empty());
  ASSERT_FALSE(without.empty());
  const cv::Rect all(0, 0, with_lone.cols, with_lone.rows);
  EXPECT_GT(colouredIn(with_lone, all), colouredIn(without, all) + 10);
}

TEST(Plot, TitlesAndLabelsAreQuotedForGnuplot) {
  TempDir dir;
  rp::PlotOptions o;
  // Quotes, backslashes, a newline, gnuplot syntax and enhanced-text markup are all text.
  o.title = "it's a \"test\"; plot sin(x) \\n $d0 @ a_b^c {x}";
  o.x_label = "step'\nnext";
  o.y_label = "loss [`date`]";
  rp::Series s{"o'clock \\ series", {0, 1, 2}, {1, 2, 3}},
      t{"second; set output '/tmp/x.png'", {0, 1, 2}, {3, 2, 1}};
  const std::string path = dir.file("it's here/quoted.png");
  rp::saveLinePlot(path, {s, t}, o);
  const cv::Mat img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  EXPECT_GT(pixelsOf(img, kBlue), 50);
  EXPECT_GT(pixelsOf(img, kOrange), 50);
  EXPECT_FALSE(fs::exists("/tmp/x.png") &&
               fs::last_write_time("/tmp/x.png") > fs::last_write_time(path));
}

TEST(Plot, InvalidInputsThrow) {
  TempDir dir;
  rp::Series bad{"bad", {1, 2, 3}, {1, 2}};
  EXPECT_THROW(rp::saveLinePlot(dir.file("bad.png"), {bad}), std::invalid_argument);
  rp::PlotOptions tiny;
  tiny.width = 10;
  tiny.height = 10;
  EXPECT_THROW(rp::saveLinePlot(dir.file("tiny.png"), {}, tiny), std::invalid_argument);
  rp::Series ok{"ok", {1, 2}, {1, 2}};
  // A path whose parent is a file cannot be written.
  std::ofstream(dir.file("afile")) << "x";
  EXPECT_THROW(rp::saveLinePlot(dir.file("afile/plot.png"), {ok}), std::runtime_error);
  EXPECT_THROW(rp::saveLinePlot(dir.file("plot.unknownext"), {ok}), std::runtime_error);
  rp::PlotOptions empty_range;
  empty_range.x_min = empty_range.x_max = 1.0;
  EXPECT_THROW(rp::saveLinePlot(dir.file("range.png"), {ok}, empty_range), std::invalid_argument);
  // gnuplot itself cannot open the output (a folder of that name): its message reaches the
  // caller with the file name, and no file is left behind.
  fs::create_directories(dir.file("folder.png"));
  try {
    rp::saveLinePlot(dir.file("folder.png"), {ok});
    ADD_FAILURE() << "no error for an output that is a folder";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(dir.file("folder.png")), std::string::npos) << what;
    EXPECT_NE(what.find("gnuplot"), std::string::npos) << what;
    EXPECT_NE(what.find("cannot open"), std::string::npos) << what;
  }
  EXPECT_TRUE(fs::is_directory(dir.file("folder.png")));
}

TEST(Plot, FixedRangesClipFarOffPoints) {
  TempDir dir;
  rp::Series s{"s", {0, 1, 2, 3}, {0, 1e12, -1e12, 1}};
  rp::PlotOptions o;
  o.y_min = 0;
  o.y_max = 2;
  o.x_min = 0.5;
  o.x_max = 2.5;
  o.width = 400;
  o.height = 300;
  rp::saveLinePlot(dir.file("clip.png"), {s}, o);
  EXPECT_FALSE(cv::imread(dir.file("clip.png")).empty());
}

TEST(Plot, ScatterWithDiagonal) {
  TempDir dir;
  rp::Series points{"pred", {}, {}};
  for (int i = 0; i < 50; ++i) {
    points.x.push_back(i / 50.0);
    points.y.push_back(i / 50.0 + ((i % 2) ? 0.02 : -0.02));
  }
  points.x.push_back(NAN);
  points.y.push_back(0.5);
  rp::PlotOptions o;
  o.width = 500;
  o.height = 500;
  o.x_label = "analytic";
  o.y_label = "predicted";
  rp::saveScatterPlot(dir.file("scatter.png"), {points}, o, true);
  const cv::Mat img = cv::imread(dir.file("scatter.png"));
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.size(), cv::Size(500, 500));
  // Points lie along the diagonal: colour near the lower-left and upper-right corners of the
  // plot area, none in the upper-left and lower-right.
  EXPECT_GT(colouredIn(img, cv::Rect(0, 250, 250, 250)), 0);
  EXPECT_GT(colouredIn(img, cv::Rect(250, 0, 250, 250)), 0);
  EXPECT_EQ(colouredIn(img, cv::Rect(100, 60, 100, 100)), 0);
  EXPECT_EQ(colouredIn(img, cv::Rect(330, 300, 100, 100)), 0);
}

TEST(Plot, GroupedBarChartAndManyLongLabels) {
  TempDir dir;
  rp::PlotOptions o;
  o.title = "per-object success";
  o.y_label = "success rate";
  rp::saveBarChart(dir.file("bars.png"), {"mug", "bowl", "box"}, {{0.9, 0.5, 0.7}, {0.8, NAN, 0.6}},
                   {"panda", "widowx"}, o);
  const cv::Mat bars = cv::imread(dir.file("bars.png"));
  ASSERT_FALSE(bars.empty());
  EXPECT_EQ(bars.size(), cv::Size(900, 560));
  EXPECT_GT(colouredIn(bars, cv::Rect(0, 0, bars.cols, bars.rows)), 5000);

  std::vector<std::string> labels;
  std::vector<double> values;
  for (int i = 0; i < 60; ++i) {
    labels.push_back("object_with_a_really_long_name_" + std::to_string(i));
    values.push_back(i % 10);
  }
  rp::saveBarChart(dir.file("many.png"), labels, {values}, {}, o);
  const cv::Mat many = cv::imread(dir.file("many.png"));
  ASSERT_FALSE(many.empty());
  EXPECT_EQ(many.size(), cv::Size(900, 560));
  // Truncated vertical labels leave most of the height to the bars.
  EXPECT_GT(colouredIn(many, cv::Rect(0, 100, many.cols, 150)), 500);

  EXPECT_THROW(rp::saveBarChart(dir.file("x.png"), {"a", "b"}, {{1}}, {}), std::invalid_argument);
  EXPECT_THROW(rp::saveBarChart(dir.file("x.png"), {"a", "b"}, {{1, 2}}, {}, o, {{1}}),
               std::invalid_argument);
  EXPECT_THROW(rp::saveBarChart(dir.file("x.png"), {"a"}, {{1}, {2}}, {"one"}),
               std::invalid_argument);
}

TEST(Plot, BarChartErrorBars) {
  TempDir dir;
  rp::PlotOptions o;
  o.y_min = 0.0;
  o.y_max = 100.0;
  o.width = 600;
  o.height = 400;
  // 26 bars: too many for values over the bars, so only the error bars differ.
  std::vector<std::string> columns;
  std::vector<std::vector<double>> means(2), spread(2);
  for (int i = 0; i < 13; ++i) {
    columns.push_back("c" + std::to_string(i));
    means[0].push_back(60);
    means[1].push_back(40);
    spread[0].push_back(15);
    spread[1].push_back(i % 2 ? NAN : 20);
  }
  rp::saveBarChart(dir.file("plain.png"), columns, means, {"a", "b"}, o);
  rp::saveBarChart(dir.file("spread.png"), columns, means, {"a", "b"}, o, spread);
  const cv::Mat plain = cv::imread(dir.file("plain.png")),
                with = cv::imread(dir.file("spread.png"));
  ASSERT_FALSE(plain.empty());
  ASSERT_FALSE(with.empty());
  EXPECT_EQ(with.size(), cv::Size(600, 400));
  // Same bars, plus 20 dark error bars (the NaN ones draw none).
  EXPECT_NEAR(pixelsOf(plain, kBlue), pixelsOf(with, kBlue), 0.05 * pixelsOf(plain, kBlue));
  const cv::Rect all(0, 0, 600, 400);
  EXPECT_GT(inkIn(with, all), inkIn(plain, all) + 20 * 15);

  // All-NaN errors draw the same picture as none (values over the bars included).
  const std::vector<std::string> two = {"x", "y"};
  rp::saveBarChart(dir.file("none.png"), two, {{60, 50}}, {}, o);
  rp::saveBarChart(dir.file("nan.png"), two, {{60, 50}}, {}, o, {{NAN, NAN}});
  const cv::Mat none = cv::imread(dir.file("none.png")), nan = cv::imread(dir.file("nan.png"));
  ASSERT_EQ(none.size(), nan.size());
  EXPECT_EQ(cv::norm(none, nan, cv::NORM_L1), 0.0);
  EXPECT_GT(inkIn(none, cv::Rect(0, 0, 600, 400)), 0);
}

TEST(Plot, HistogramSingleAndOverlaid) {
  TempDir dir;
  rp::Series a{"a", {}, {}}, b{"b", {}, {}};
  for (int i = 0; i < 1000; ++i) {
    a.y.push_back((i % 100) / 100.0);       // uniform on [0, 1)
    b.y.push_back(0.5 + (i % 10) / 100.0);  // narrow, on the right half
  }
  a.y.push_back(NAN);
  rp::PlotOptions o;
  o.width = 600;
  o.height = 400;
  rp::saveHistogram(dir.file("h1.png"), {a}, 20, o);
  const cv::Mat h1 = cv::imread(dir.file("h1.png"));
  ASSERT_FALSE(h1.empty());
  EXPECT_EQ(h1.size(), cv::Size(600, 400));
  EXPECT_GT(colouredIn(h1, cv::Rect(0, 0, 600, 400)), 10000);  // filled bins
  rp::saveHistogram(dir.file("h2.png"), {a, b}, 20, o);
  const cv::Mat h2 = cv::imread(dir.file("h2.png"));
  ASSERT_FALSE(h2.empty());
  EXPECT_GT(pixelsOf(h2, kBlue), 100);  // outlines
  EXPECT_GT(pixelsOf(h2, kOrange), 100);
  o.log_y = true;
  rp::saveHistogram(dir.file("h3.png"), {a, b}, 50, o);
  EXPECT_FALSE(cv::imread(dir.file("h3.png")).empty());
  EXPECT_THROW(rp::saveHistogram(dir.file("h4.png"), {a}, 0, o), std::invalid_argument);
  rp::Series constant{"c", {}, {2, 2, 2}};
  rp::saveHistogram(dir.file("h5.png"), {constant}, 10);
  EXPECT_FALSE(cv::imread(dir.file("h5.png")).empty());
}

// ---- progress ----------------------------------------------------------------------------------

TEST(Progress, FormatDuration) {
  EXPECT_EQ(rp::formatDuration(0), "0s");
  EXPECT_EQ(rp::formatDuration(42.2), "42s");
  EXPECT_EQ(rp::formatDuration(59.6), "1m00s");
  EXPECT_EQ(rp::formatDuration(312), "5m12s");
  EXPECT_EQ(rp::formatDuration(3720), "1h02m");
  EXPECT_EQ(rp::formatDuration(7199), "2h00m");
  EXPECT_EQ(rp::formatDuration(NAN), "--");
  EXPECT_EQ(rp::formatDuration(INFINITY), "--");
  EXPECT_EQ(rp::formatDuration(-1), "--");
}

TEST(Progress, LineShowsCountsRateAndEta) {
  std::ostringstream out;
  rp::ProgressBar bar("dataset", 2000, "obj", false, &out, 1000.0);
  EXPECT_NE(bar.line().find("--"), std::string::npos);  // no rate, no ETA yet
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  bar.add(912);
  bar.setSuffix("loss 0.123");
  const std::string line = bar.line();
  EXPECT_EQ(line.rfind("dataset [", 0), 0u) << line;
  EXPECT_NE(line.find("912/2000"), std::string::npos) << line;
  EXPECT_NE(line.find("45.6 %"), std::string::npos) << line;
  EXPECT_TRUE(std::regex_search(line, std::regex(R"([0-9.]+ obj/s)"))) << line;
  EXPECT_TRUE(
      std::regex_search(line, std::regex(R"(ETA ([0-9]+h[0-9]{2}m|[0-9]+m[0-9]{2}s|[0-9]+s))")))
      << line;
  EXPECT_NE(line.find("loss 0.123"), std::string::npos) << line;
  EXPECT_EQ(line.find('\r'), std::string::npos);
  EXPECT_GT(bar.rate(), 0.0);
  EXPECT_EQ(bar.done(), 912u);
}

TEST(Progress, PerMinuteRateAndResumeCountsOnlyThisRun) {
  std::ostringstream out;
  rp::ProgressBar bar("gen", 200, "obj", true, &out, 1000.0, /*initial=*/100);
  EXPECT_EQ(bar.rate(), 0.0);  // the 100 done before do not count
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  bar.add(1);
  // One item in ~0.1 s: ~10/s. Counting the resumed 100 would claim ~1000/s.
  EXPECT_LT(bar.rate(), 20.0);
  EXPECT_GT(bar.rate(), 1.0);
  EXPECT_NE(bar.line().find("101/200"), std::string::npos);
  EXPECT_NE(bar.line().find("obj/min"), std::string::npos) << bar.line();
}

TEST(Progress, NonTtyIsThrottledAndEndsWithFinalLine) {
  std::ostringstream out;
  {
    rp::ProgressBar bar("train", 100000, "steps", false, &out, 0.2);
    const auto start = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - start < std::chrono::milliseconds(500)) {
      bar.add(1);
    }
    bar.finish();
    bar.finish();  // idempotent
  }                // and the destructor adds nothing either
  const std::string text = out.str();
  EXPECT_EQ(text.find('\r'), std::string::npos);
  const int lines = countLines(text);
  EXPECT_GE(lines, 2);  // at least one periodic line and the final one
  EXPECT_LE(lines, 4);  // 0.5 s at one line per 0.2 s, plus the final line
  const std::string last = text.substr(text.rfind('\n', text.size() - 2) + 1);
  EXPECT_NE(last.find("done in"), std::string::npos) << last;
}

TEST(Progress, DestructorFinishesAndUnknownTotal) {
  std::ostringstream out;
  {
    rp::ProgressBar bar("scan", 0, "files", false, &out, 1000.0);
    bar.add(7);
  }
  EXPECT_EQ(countLines(out.str()), 1);
  EXPECT_NE(out.str().find("scan  7"), std::string::npos) << out.str();
}

TEST(Progress, ConcurrentAdds) {
  std::ostringstream out;
  rp::ProgressBar bar("workers", 4000, "it", false, &out, 0.0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&bar] {
      for (int i = 0; i < 1000; ++i) bar.add();
    });
  }
  for (auto& t : threads) t.join();
  bar.finish();
  EXPECT_EQ(bar.done(), 4000u);
  // log_interval 0: a whole line per add, never interleaved.
  std::istringstream lines(out.str());
  std::string line;
  int count = 0;
  while (std::getline(lines, line)) {
    ++count;
    ASSERT_EQ(line.rfind("workers [", 0), 0u) << line;
  }
  EXPECT_EQ(count, 4001);
}
