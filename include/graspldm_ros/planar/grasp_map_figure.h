// One figure of an image's ground-truth grasp maps, like Fig. 3 of the Gaussian grasp-map study:
// per angle bin a row of four panels, the depth image with that bin's rectangles drawn, then the
// binary, soft and strong quality maps (viridis, 0 to 1), each labelled, with a colour bar.
// Used by plot_grasp_maps and reusable by the dataset tools. ROS-free (OpenCV drawing only).
#ifndef GRASPLDM_ROS_PLANAR_GRASP_MAP_FIGURE_H
#define GRASPLDM_ROS_PLANAR_GRASP_MAP_FIGURE_H

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "graspldm_ros/planar/planar_grasp.h"

namespace graspldm_ros::planar {

struct GraspMapFigureOptions {
  int bins = 1;               ///< angle bins N: rows of the figure
  double sigma_soft = 2.0;    ///< σ of the soft map
  double sigma_strong = 0.5;  ///< σ of the strong map
  std::string title;          ///< printed above the grid when not empty
};

/// The figure (CV_8UC3, BGR) for a CV_32FC1 depth image (metres; non-finite pixels drawn black)
/// and its rectangles in that image's pixels. Throws std::invalid_argument for an empty or
/// non-float depth or bad options (bins < 1, σ ≤ 0).
cv::Mat graspMapFigure(const cv::Mat& depth, const std::vector<PlanarGrasp>& grasps,
                       const GraspMapFigureOptions& options = {});

/// Where panel `column` (0 depth, 1 binary, 2 soft, 3 strong) of row `bin` lies in the figure of
/// an image of size `image`.
cv::Rect graspMapFigurePanel(const GraspMapFigureOptions& options, cv::Size image, int bin,
                             int column);

/// The depth panel alone: depth as grey (near bright), rectangles drawn over it (green sides,
/// red jaw edges at ±width/2 along the closing axis).
cv::Mat depthPanel(const cv::Mat& depth, const std::vector<PlanarGrasp>& grasps);

}  // namespace graspldm_ros::planar

#endif  // GRASPLDM_ROS_PLANAR_GRASP_MAP_FIGURE_H
