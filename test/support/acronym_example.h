// The shared ACRONYM example (docs/evaluation.md): 2000 Panda grasps on a ShapeNetSem mug with FleX
// labels. GRASPLDM_SHARED_DIR comes from the build (CMakeLists.txt).
#pragma once

#include <string>

#ifndef GRASPLDM_SHARED_DIR
#error "GRASPLDM_SHARED_DIR must be defined by the build"
#endif

namespace graspldm_ros::test_support {

/// Mesh root of the example: object/file of the .h5 is relative to it.
inline const std::string kAcronymDir = std::string(GRASPLDM_SHARED_DIR) + "/data/acronym";
inline const std::string kAcronymMugFile =
    kAcronymDir + "/Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903.h5";

}  // namespace graspldm_ros::test_support
