// The grasp-map figure: its grid, the panels' content and the rectangles drawn on the depth.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "graspldm_ros/planar/grasp_map_figure.h"
#include "../support/planar_rect.h"

namespace planar = graspldm_ros::planar;
using planar::PlanarGrasp;

namespace {

using graspldm_ros::test_support::rect;

cv::Vec3b viridis(int value) {
  cv::Mat v(1, 1, CV_8UC1, cv::Scalar(value)), c;
  cv::applyColorMap(v, c, cv::COLORMAP_VIRIDIS);
  return c.at<cv::Vec3b>(0, 0);
}

}  // namespace

TEST(GraspMapFigure, RowPerBinOfDepthAndThreeQualityPanels) {
  cv::Mat depth(96, 128, CV_32FC1, cv::Scalar(1.0f));
  depth(cv::Rect(40, 30, 40, 30)).setTo(0.9f);
  // One rectangle in bin 0 (θ = 0) and one in bin 1 of 3 (θ = −80°).
  const std::vector<PlanarGrasp> grasps = {rect(60, 45, 0.0, 48, 16),
                                           rect(100, 70, -80.0 * M_PI / 180.0, 30, 10)};
  planar::GraspMapFigureOptions options;
  options.bins = 3;
  options.title = "test scene";
  const cv::Mat fig = planar::graspMapFigure(depth, grasps, options);
  ASSERT_EQ(fig.type(), CV_8UC3);
  const cv::Rect last = planar::graspMapFigurePanel(options, depth.size(), 2, 3);
  EXPECT_GE(fig.cols, last.x + last.width);
  EXPECT_GE(fig.rows, last.y + last.height);
  EXPECT_LT(fig.cols, last.x + last.width + 20);

  // Bin 0: every quality map is 1 at the rectangle's centre, 0 far from it.
  for (int column = 1; column <= 3; ++column) {
    const cv::Rect p = planar::graspMapFigurePanel(options, depth.size(), 0, column);
    EXPECT_EQ(fig.at<cv::Vec3b>(p.y + 45, p.x + 60), viridis(255)) << column;
    EXPECT_EQ(fig.at<cv::Vec3b>(p.y + 5, p.x + 5), viridis(0)) << column;
    // The other bins' maps do not show it.
    const cv::Rect q = planar::graspMapFigurePanel(options, depth.size(), 2, column);
    EXPECT_EQ(fig.at<cv::Vec3b>(q.y + 45, q.x + 60), viridis(0)) << column;
  }
  // Soft covers the whole rectangle, binary and strong only its centre third: at x̂ = 0.75.
  const cv::Rect binary = planar::graspMapFigurePanel(options, depth.size(), 0, 1);
  const cv::Rect soft = planar::graspMapFigurePanel(options, depth.size(), 0, 2);
  EXPECT_EQ(fig.at<cv::Vec3b>(binary.y + 45, binary.x + 78), viridis(0));
  EXPECT_NE(fig.at<cv::Vec3b>(soft.y + 45, soft.x + 78), viridis(0));
  // Bin 1 holds the second rectangle.
  const cv::Rect bin1 = planar::graspMapFigurePanel(options, depth.size(), 1, 1);
  EXPECT_EQ(fig.at<cv::Vec3b>(bin1.y + 70, bin1.x + 100), viridis(255));

  // The depth panel: near is brighter, the jaw edges (x = 36 and 84 at row 45) red.
  const cv::Rect d = planar::graspMapFigurePanel(options, depth.size(), 0, 0);
  const cv::Vec3b table = fig.at<cv::Vec3b>(d.y + 5, d.x + 5);
  const cv::Vec3b block = fig.at<cv::Vec3b>(d.y + 35, d.x + 45);
  EXPECT_GT(block[0], table[0]);
  const cv::Vec3b jaw = fig.at<cv::Vec3b>(d.y + 45, d.x + 36);
  EXPECT_GT(jaw[2], 150);
  EXPECT_LT(jaw[1], 100);
  // The second rectangle is not drawn in bin 0's depth panel, but in bin 1's.
  const cv::Rect d1 = planar::graspMapFigurePanel(options, depth.size(), 1, 0);
  EXPECT_EQ(fig.at<cv::Vec3b>(d.y + 70, d.x + 100), table);
  cv::Mat diff;
  cv::absdiff(fig(d1), fig(d), diff);
  EXPECT_GT(cv::countNonZero(diff.reshape(1)), 0);

  // Labels and title are drawn on the white background.
  cv::Mat strip = fig(cv::Rect(0, 0, fig.cols, 20)).clone().reshape(1);
  EXPECT_GT(cv::countNonZero(strip < 200), 0);
}

TEST(GraspMapFigure, RejectsBadInput) {
  EXPECT_THROW(planar::graspMapFigure(cv::Mat(), {}), std::invalid_argument);
  EXPECT_THROW(planar::graspMapFigure(cv::Mat(8, 8, CV_8UC1), {}), std::invalid_argument);
  planar::GraspMapFigureOptions bad;
  bad.sigma_soft = 0.0;
  EXPECT_THROW(planar::graspMapFigure(cv::Mat(8, 8, CV_32FC1, cv::Scalar(1.0f)), {}, bad),
               std::invalid_argument);
  // A flat depth with no rectangle still gives a figure.
  const cv::Mat fig = planar::graspMapFigure(cv::Mat(8, 8, CV_32FC1, cv::Scalar(1.0f)), {});
  EXPECT_FALSE(fig.empty());
}
