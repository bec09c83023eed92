// Checkpoints of the GraspLDM trainer (model/trainer.h): weights, optimiser and the run state
// that makes a resumed run bit-identical to an uninterrupted one. Internal to src/model.
#pragma once

#include <map>
#include <random>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "networks.h"

namespace graspldm_ros::model::detail {

/// The loss columns of training.csv, in order.
const std::vector<std::string>& lossColumns();

/// Loss terms of the steps since the last training.csv row.
struct Accumulator {
  std::map<std::string, double> sum;
  int count = 0;
  void add(const std::map<std::string, double>& values);
  double mean(const std::string& k) const;  ///< NaN when the term was never added
  void clear();
};

/// Besides weights and optimiser: everything else that decides the rest of a run, so that a
/// resumed run is bit-identical to an uninterrupted one.
struct RunState {
  torch::Tensor rng;        ///< the batch sampler's std::mt19937_64
  torch::Tensor torch_rng;  ///< torch's default CPU generator (latent and diffusion noise)
  std::vector<int> order;   ///< the sampler's remaining shuffled pass
  Accumulator acc;          ///< loss rows not yet logged
};

/// Writes the checkpoint atomically (a temporary file renamed over `path`).
void saveCheckpoint(const std::string& path, GraspLdmNet& net, GraspLdmNet& ema,
                    torch::optim::Adam& opt, int stage, int step, const std::mt19937_64& rng,
                    const std::vector<int>& order, const Accumulator& acc);

struct CheckpointState {
  int stage = 1, step = 0;  // stage's completed steps
};

/// Stage and step of a checkpoint, without loading its weights.
CheckpointState peekCheckpoint(const std::string& path);

/// Restores weights and optimiser; fills `run` and returns true when the checkpoint holds the
/// run state (checkpoints written before it was recorded do not).
bool loadCheckpoint(const std::string& path, GraspLdmNet& net, GraspLdmNet& ema,
                    torch::optim::Adam& opt, RunState& run);

}  // namespace graspldm_ros::model::detail
