#include "graspldm_ros/data/dataset_shards.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "dataset_generator.h"
#include "graspldm_ros/data/grasp_dataset.h"
#include "graspldm_ros/data/hdf5_compare.h"

namespace graspldm_ros::data {
namespace {

namespace fs = std::filesystem;

std::string readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Hard-links `from` to `to` (replacing `to`), or copies it across file systems.
bool linkOrCopy(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::create_directories(to.parent_path(), ec);
  fs::remove(to, ec);
  fs::create_hard_link(from, to, ec);
  if (!ec) return true;
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec)
    throw AcronymError("cannot copy '" + from.string() + "' to '" + to.string() +
                       "': " + ec.message());
  return false;
}

std::string describe(const std::vector<std::string>& names, std::size_t max = 5) {
  std::string s;
  for (std::size_t i = 0; i < names.size() && i < max; ++i) s += (i ? ", " : "") + names[i];
  if (names.size() > max) s += ", ...";
  return s;
}

}  // namespace

MergeSummary mergeDatasetShards(const std::vector<std::string>& shard_dirs,
                                const std::string& out_dir, bool write_stats) {
  if (shard_dirs.empty()) throw AcronymError("merge: no shard folders given");
  MergeSummary summary;
  std::vector<core::ShardRecord> records;
  std::vector<DatasetManifest> manifests;
  try {
    for (const std::string& dir : shard_dirs) records.push_back(core::readShardRecord(dir));
    core::checkShardSet(records, shard_dirs);
  } catch (const std::runtime_error& e) {
    throw AcronymError(std::string("merge: ") + e.what());
  }
  for (const std::string& dir : shard_dirs) {
    manifests.push_back(DatasetManifest::read(dir));
    if (manifests.back().config_yaml != manifests.front().config_yaml ||
        manifests.back().gripper != manifests.front().gripper ||
        manifests.back().trial_protocol_version != manifests.front().trial_protocol_version) {
      throw AcronymError("merge: " + dir + " and " + shard_dirs.front() +
                         " come from different runs (config, gripper or trial protocol differ)");
    }
  }

  // Every object of the run must be finished in the shard that owns it.
  std::map<std::string, std::pair<std::size_t, ManifestEntry>> entries;  // name → (shard, entry)
  for (std::size_t s = 0; s < manifests.size(); ++s) {
    for (const ManifestEntry& e : manifests[s].objects) {
      if (!records[s].shard.owns(e.name)) continue;  // left over from another layout
      entries[e.name] = {s, e};
    }
  }
  std::map<std::size_t, std::vector<std::string>> unfinished;
  for (const std::string& name : records.front().items) {
    if (entries.count(name)) continue;
    for (std::size_t s = 0; s < records.size(); ++s) {
      if (records[s].shard.owns(name)) unfinished[s].push_back(name);
    }
  }
  if (!unfinished.empty()) {
    std::string message = "merge: not every object is finished:";
    for (const auto& [s, names] : unfinished) {
      message += " shard " + records[s].shard.str() + " (" + shard_dirs[s] +
                 "): " + std::to_string(names.size()) + " missing (" + describe(names) + ");";
    }
    throw AcronymError(message + " run those shards again: they resume");
  }

  DatasetManifest merged;
  merged.gripper = manifests.front().gripper;
  merged.config_yaml = manifests.front().config_yaml;
  merged.trial_protocol_version = manifests.front().trial_protocol_version;
  std::error_code ec;
  fs::remove(fs::path(out_dir) / "manifest.json", ec);
  for (const std::string& name : records.front().items) {
    const auto& [s, e] = entries.at(name);
    for (const std::string& file : {e.mesh_file, e.grasp_file}) {
      const fs::path from = fs::path(shard_dirs[s]) / file;
      if (!fs::exists(from)) throw AcronymError("merge: '" + from.string() + "' does not exist");
      if (linkOrCopy(from, fs::path(out_dir) / file)) ++summary.linked;
    }
    merged.objects.push_back(e);
  }
  merged.write(out_dir);
  if (write_stats) writeDatasetStats(out_dir);
  summary.shards = records.size();
  summary.objects = merged.objects.size();
  return summary;
}

std::vector<std::string> compareDatasets(const std::string& a, const std::string& b,
                                         std::size_t max_differences) {
  std::vector<std::string> out;
  const auto add = [&](const std::string& line) {
    if (out.size() < max_differences) out.push_back(line);
  };
  const std::string ma = readBytes(fs::path(a) / "manifest.json");
  const std::string mb = readBytes(fs::path(b) / "manifest.json");
  if (ma.empty() || mb.empty()) {
    add("manifest.json missing in " + (ma.empty() ? a : b));
    return out;
  }
  if (ma != mb) add("manifest.json differs");
  const DatasetManifest da = DatasetManifest::read(a), db = DatasetManifest::read(b);
  std::map<std::string, ManifestEntry> in_b;
  for (const ManifestEntry& e : db.objects) in_b[e.name] = e;
  for (const ManifestEntry& e : da.objects) {
    if (out.size() >= max_differences) break;
    const auto it = in_b.find(e.name);
    if (it == in_b.end()) {
      add(e.name + ": only in " + a);
      continue;
    }
    if (readBytes(fs::path(a) / e.mesh_file) != readBytes(fs::path(b) / it->second.mesh_file)) {
      add(e.mesh_file + ": bytes differ");
    }
    for (const std::string& d :
         compareHdf5Files((fs::path(a) / e.grasp_file).string(),
                          (fs::path(b) / it->second.grasp_file).string(), max_differences)) {
      add(e.grasp_file + " " + d);
    }
    in_b.erase(it);
  }
  for (const auto& [name, e] : in_b) add(name + ": only in " + b);
  return out;
}

}  // namespace graspldm_ros::data
