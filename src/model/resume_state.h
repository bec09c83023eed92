// Random-number state in training checkpoints, shared by the GraspLDM trainer and the critic
// trainer: a resumed run must draw exactly what the uninterrupted run would have drawn.
// Internal to src/model.
#pragma once

#include <cstdint>
#include <cstring>
#include <mutex>
#include <random>
#include <sstream>
#include <string>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

namespace graspldm_ros::model::detail {

/// Bytes as a uint8 tensor (archives hold tensors only).
inline torch::Tensor bytesToTensor(const std::string& bytes) {
  auto t = torch::empty({static_cast<std::int64_t>(bytes.size())}, torch::kUInt8);
  if (!bytes.empty()) std::memcpy(t.data_ptr<std::uint8_t>(), bytes.data(), bytes.size());
  return t;
}

inline std::string tensorToBytes(const torch::Tensor& tensor) {
  const auto t = tensor.to(torch::kUInt8).contiguous();
  return std::string(reinterpret_cast<const char*>(t.data_ptr<std::uint8_t>()),
                     static_cast<std::size_t>(t.numel()));
}

/// The engine's full state (std::mt19937_64's text form, exact by the standard).
inline torch::Tensor engineState(const std::mt19937_64& rng) {
  std::ostringstream s;
  s << rng;
  return bytesToTensor(s.str());
}

inline void setEngineState(std::mt19937_64& rng, const torch::Tensor& state) {
  std::istringstream s(tensorToBytes(state));
  s >> rng;
  if (s.fail()) throw std::runtime_error("invalid random-engine state");
}

/// torch's default CPU generator (torch::randn, randint, randn_like, dropout without a
/// generator argument), including its cached normal samples.
inline torch::Tensor torchRngState() {
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  return gen.get_state();
}

inline void setTorchRngState(const torch::Tensor& state) {
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  gen.set_state(state);
}

}  // namespace graspldm_ros::model::detail
