// Resuming a CSV log after a kill, shared by the GraspLDM trainer and the critic trainer.
// Internal to src/model (defined in trainer_checkpoint.cpp).
#pragma once

#include <string>

namespace graspldm_ros::model::detail {

/// Keeps the header and the complete rows with step ≤ last_step (a resumed run rewrites what
/// came after its checkpoint; a row cut by the kill is dropped).
void truncateCsv(const std::string& path, int last_step);

}  // namespace graspldm_ros::model::detail
