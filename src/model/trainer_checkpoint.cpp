#include "trainer_checkpoint.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>

#include "resume_state.h"
#include "training_csv.h"
#include "graspldm_ros/model/grasp_ldm.h"

namespace graspldm_ros::model::detail {

const std::vector<std::string>& lossColumns() {
  static const std::vector<std::string> c{"classification", "reconstruction", "kld",
                                          "latent",         "quality",        "denoising",
                                          "vae_total",      "ldm_total"};
  return c;
}

void Accumulator::add(const std::map<std::string, double>& values) {
  for (const auto& [k, v] : values) sum[k] += v;
  ++count;
}

double Accumulator::mean(const std::string& k) const {
  auto it = sum.find(k);
  return it == sum.end() || count == 0 ? std::numeric_limits<double>::quiet_NaN()
                                       : it->second / count;
}

void Accumulator::clear() {
  sum.clear();
  count = 0;
}

void saveCheckpoint(const std::string& path, GraspLdmNet& net, GraspLdmNet& ema,
                    torch::optim::Adam& opt, int stage, int step, const std::mt19937_64& rng,
                    const std::vector<int>& order, const Accumulator& acc) {
  torch::serialize::OutputArchive archive, a_net, a_ema, a_opt, a_log;
  net->save(a_net);
  ema->save(a_ema);
  opt.save(a_opt);
  archive.write("net", a_net);
  archive.write("ema", a_ema);
  archive.write("optimizer", a_opt);
  archive.write("stage", torch::tensor(static_cast<std::int64_t>(stage)));
  archive.write("step", torch::tensor(static_cast<std::int64_t>(step)));
  archive.write("rng", engineState(rng));
  archive.write("torch_rng", torchRngState());
  auto order_tensor = torch::empty({static_cast<std::int64_t>(order.size())}, torch::kLong);
  std::copy(order.begin(), order.end(), order_tensor.data_ptr<std::int64_t>());
  archive.write("sampler_order", order_tensor);
  a_log.write("count", torch::tensor(static_cast<std::int64_t>(acc.count)));
  for (const auto& [name, sum] : acc.sum)
    a_log.write("sum_" + name, torch::tensor(sum, torch::kFloat64));
  archive.write("log", a_log);
  const std::string tmp = path + ".tmp";
  archive.save_to(tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw ModelError("cannot rename to " + path);
}

CheckpointState peekCheckpoint(const std::string& path) {
  torch::serialize::InputArchive archive;
  archive.load_from(path);
  torch::Tensor stage, step;
  archive.read("stage", stage);
  archive.read("step", step);
  return {static_cast<int>(stage.item<std::int64_t>()),
          static_cast<int>(step.item<std::int64_t>())};
}

bool loadCheckpoint(const std::string& path, GraspLdmNet& net, GraspLdmNet& ema,
                    torch::optim::Adam& opt, RunState& run) {
  torch::serialize::InputArchive archive, a_net, a_ema, a_opt, a_log;
  archive.load_from(path);
  archive.read("net", a_net);
  archive.read("ema", a_ema);
  archive.read("optimizer", a_opt);
  net->load(a_net);
  ema->load(a_ema);
  opt.load(a_opt);
  torch::Tensor order;
  if (!archive.try_read("rng", run.rng) || !archive.try_read("torch_rng", run.torch_rng) ||
      !archive.try_read("sampler_order", order) || !archive.try_read("log", a_log)) {
    return false;
  }
  run.order.clear();
  const auto o = order.to(torch::kLong).contiguous();
  const std::int64_t* po = o.data_ptr<std::int64_t>();
  for (std::int64_t i = 0; i < o.numel(); ++i) run.order.push_back(static_cast<int>(po[i]));
  torch::Tensor count;
  a_log.read("count", count);
  run.acc.clear();
  run.acc.count = static_cast<int>(count.item<std::int64_t>());
  for (const auto& name : lossColumns()) {
    torch::Tensor sum;
    if (a_log.try_read("sum_" + name, sum)) run.acc.sum[name] = sum.item<double>();
  }
  return true;
}

void truncateCsv(const std::string& path, int last_step) {
  std::ifstream in(path);
  if (!in) return;
  std::string header, line, kept;
  if (!std::getline(in, header)) return;
  const auto fields = std::count(header.begin(), header.end(), ',');
  kept = header + "\n";
  while (std::getline(in, line)) {
    if (std::count(line.begin(), line.end(), ',') != fields) continue;
    try {
      if (std::stod(line.substr(0, line.find(','))) <= last_step) kept += line + "\n";
    } catch (const std::exception&) {
    }
  }
  in.close();
  std::ofstream out(path + ".tmp");
  out << kept;
  out.close();
  std::rename((path + ".tmp").c_str(), path.c_str());
}

}  // namespace graspldm_ros::model::detail
