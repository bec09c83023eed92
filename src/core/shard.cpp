#include "graspldm_ros/core/shard.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "graspldm_ros/core/hashing.h"

namespace graspldm_ros::core {

namespace {

// Whole decimal number, or nullopt-like -1.
long parseCount(const std::string& text) {
  if (text.empty() || text.size() > 9) return -1;
  for (char c : text) {
    if (c < '0' || c > '9') return -1;
  }
  return std::stol(text);
}

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

// Salt so that shard membership is independent of the train / val / test split, which hashes
// the same names.
constexpr std::uint64_t kShardSalt = 0x5348415244ull;  // "SHARD"

}  // namespace

Shard Shard::parse(const std::string& text) {
  std::string k, n;
  if (text == "slurm") {
    k = env("SLURM_ARRAY_TASK_ID");
    n = env("SLURM_ARRAY_TASK_COUNT");
    if (k.empty() || n.empty()) {
      throw std::invalid_argument(
          "shard 'slurm': SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT are not set (run it as "
          "a task of an array job, sbatch --array=0-(N-1))");
    }
    if (!env("SLURM_ARRAY_TASK_MIN").empty() && env("SLURM_ARRAY_TASK_MIN") != "0") {
      throw std::invalid_argument(
          "shard 'slurm': the array must start at 0 (--array=0-(N-1)), got " +
          env("SLURM_ARRAY_TASK_MIN"));
    }
  } else {
    const auto slash = text.find('/');
    if (slash == std::string::npos) {
      throw std::invalid_argument("shard '" + text + "': expected K/N (e.g. 0/4) or slurm");
    }
    k = text.substr(0, slash);
    n = text.substr(slash + 1);
  }
  const long ki = parseCount(k), ni = parseCount(n);
  if (ki < 0 || ni < 1 || ki >= ni) {
    throw std::invalid_argument("shard '" + k + "/" + n +
                                "': expected whole numbers K/N with 0 <= K < N");
  }
  return Shard{static_cast<int>(ki), static_cast<int>(ni)};
}

bool Shard::owns(std::string_view key) const {
  if (count <= 1) return true;
  return splitmix64(fnv1a64(key) ^ kShardSalt) % static_cast<std::uint64_t>(count) ==
         static_cast<std::uint64_t>(index);
}

std::string Shard::str() const { return std::to_string(index) + "/" + std::to_string(count); }

void writeShardRecord(const std::string& dir, const ShardRecord& record) {
  namespace fs = std::filesystem;
  nlohmann::ordered_json j;
  j["format"] = "graspldm_shard/1";
  j["shard"] = record.shard.index;
  j["shards"] = record.shard.count;
  j["items"] = record.items;
  std::error_code ec;
  fs::create_directories(dir, ec);
  const fs::path path = fs::path(dir) / "shard.json", tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << j.dump(2) << "\n";
    if (!out.flush()) throw std::runtime_error("cannot write '" + tmp.string() + "'");
  }
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot write '" + path.string() + "': " + ec.message());
}

ShardRecord readShardRecord(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "shard.json").string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error("'" + path + "' does not exist: not a shard folder");
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    ShardRecord r;
    r.shard = Shard::parse(std::to_string(j.at("shard").get<int>()) + "/" +
                           std::to_string(j.at("shards").get<int>()));
    r.items = j.at("items").get<std::vector<std::string>>();
    return r;
  } catch (const std::exception& e) {
    throw std::runtime_error("'" + path + "' is malformed: " + e.what());
  }
}

void checkShardSet(const std::vector<ShardRecord>& records, const std::vector<std::string>& dirs) {
  if (records.empty()) throw std::runtime_error("no shard folders given");
  std::map<int, std::string> by_index;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const ShardRecord& r = records[i];
    const std::string& dir = i < dirs.size() ? dirs[i] : std::to_string(i);
    if (r.shard.count != records.front().shard.count) {
      throw std::runtime_error(dir + " is shard " + r.shard.str() + " but " + dirs.front() +
                               " is shard " + records.front().shard.str());
    }
    if (r.items != records.front().items) {
      throw std::runtime_error(dir + " and " + dirs.front() +
                               " come from different runs (their work lists differ)");
    }
    if (!by_index.emplace(r.shard.index, dir).second) {
      throw std::runtime_error("shard " + r.shard.str() + " given twice (" +
                               by_index[r.shard.index] + ", " + dir + ")");
    }
  }
  std::string missing;
  const int n = records.front().shard.count;
  for (int k = 0; k < n; ++k) {
    if (!by_index.count(k)) missing += (missing.empty() ? "" : ", ") + Shard{k, n}.str();
  }
  if (!missing.empty()) throw std::runtime_error("shards missing: " + missing);
}

}  // namespace graspldm_ros::core
