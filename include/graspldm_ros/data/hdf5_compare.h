// Content comparison of two HDF5 files: the same groups, datasets and attributes with the same
// types, shapes and values. Object modification times and the file's internal layout are
// ignored, so two runs that wrote the same data compare equal even when their bytes differ.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace graspldm_ros::data {

/// The differences between the files `a` and `b` (empty = same content), one line each naming
/// the object ("/grasps/transforms: values differ (first at element 12)"), at most
/// `max_differences` lines. A file that cannot be opened is one difference.
std::vector<std::string> compareHdf5Files(const std::string& a, const std::string& b,
                                          std::size_t max_differences = 20);

}  // namespace graspldm_ros::data
