// The tiny planar dataset (config/tools/planar_tiny.yaml) generated into `dir`, for the tests
// that need real labelled images (evaluation, training). A gtest assertion failure names the
// generator's log when an object fails or no label succeeds.
#pragma once

#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "graspldm_ros/planar/planar_dataset_generator.h"

namespace graspldm_ros::test_support {

inline void generateTinyPlanarDataset(const std::string& dir) {
  const std::string package = GRASPLDM_PACKAGE_DIR;
  planar::PlanarDatasetGenerator generator(planar::PlanarDatasetConfig::fromYamlFile(
                                               package + "/config/tools/planar_tiny.yaml", package),
                                           dir, package);
  std::ostringstream log;
  planar::PlanarRunOptions options;
  options.log = &log;
  const planar::PlanarRunSummary summary = generator.run(generator.jobs(), options);
  ASSERT_EQ(summary.failed, 0u) << log.str();
  ASSERT_GT(summary.successes, 0u) << log.str();
}

}  // namespace graspldm_ros::test_support
