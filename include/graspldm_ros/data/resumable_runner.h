// The run loop both dataset generators share (data::DatasetGenerator, generate_dataset, and
// planar::PlanarDatasetGenerator, generate_planar_dataset): objects are independent, one file
// each, so a run
//
//   - keeps the rows of an earlier manifest in the folder for objects it does not cover (--limit,
//     --split, another shard) as long as their file is there, and warns when that manifest was
//     made with another config (the finished files are kept as they are);
//   - skips every object whose file already reads back (resume after a kill), before any work,
//     so the progress bar's rate counts real work only;
//   - processes the rest with core::parallelFor, rewriting the manifest (atomically, by the
//     caller's writer) after every finished object, in job order whatever the scheduling;
//   - reports a failed object and goes on.
//
// takeShard() is the --shard K/N selection both tools apply before run: core::Shard by object
// name over the run's objects, recorded in <out>/shard.json for the merge (docs/cluster.md).
#pragma once

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <ostream>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "graspldm_ros/core/shard.h"
#include "graspldm_ros/core/worker_pool.h"
#include "graspldm_ros/report/progress.h"

namespace graspldm_ros::data {

/// What a resumable run does with one kind of dataset. Entry is its manifest row (with a
/// `name`), Result what processing one object returns.
template <typename Entry, typename Result>
struct ResumableSteps {
  /// The manifest already in the folder: its config text and rows; nullopt when there is none
  /// or it does not read (it is then simply rewritten).
  std::function<std::optional<std::pair<std::string, std::vector<Entry>>>()> earlier_manifest;
  /// Whether an earlier row's object file is still in the folder.
  std::function<bool(const Entry&)> has_file;
  /// Job i's row when its file is complete (the job is skipped), else nullopt.
  std::function<std::optional<Entry>(std::size_t i)> finished;
  /// Processes job i; throws on failure.
  std::function<Result(std::size_t i)> process;
  /// The manifest row of a result.
  std::function<Entry(const Result&)> entry;
  /// Called for each result under the run's lock (the caller's totals).
  std::function<void(const Result&)> record;
  /// The progress bar's suffix after each object, from the seconds since the start.
  std::function<std::string(double seconds)> progress_suffix;
  /// Writes the manifest with these rows (called under the run's lock).
  std::function<void(const std::vector<Entry>&)> write_manifest;
};

struct ResumableRunOptions {
  std::string tool;            ///< log prefix: "[tool] ..."
  std::string progress_label;  ///< the progress bar's name
  std::string out_dir;         ///< where manifest.json is
  std::string config_yaml;     ///< this run's config text (compared with the earlier manifest's)
  std::vector<std::string> names;  ///< the jobs' object names, in run order
  int jobs = 1;                    ///< objects processed in parallel
  std::ostream* log = nullptr;     ///< warnings, failures, progress (required)
};

/// What a run did; `entries` has one row per job (nullopt: failed).
template <typename Entry>
struct ResumableRunResult {
  std::size_t generated = 0, skipped = 0, failed = 0;
  std::vector<std::string> errors;  ///< "name: message" of failed objects, then manifest errors
  std::vector<std::optional<Entry>> entries;
};

/// The names of the first `limit` jobs (all when limit < 0): ResumableRunOptions::names.
template <typename Job>
std::vector<std::string> jobNames(const std::vector<Job>& jobs, int limit) {
  const std::size_t n =
      limit >= 0 ? std::min(jobs.size(), static_cast<std::size_t>(limit)) : jobs.size();
  std::vector<std::string> names;
  for (std::size_t i = 0; i < n; ++i) names.push_back(jobs[i].name);
  return names;
}

/// The steps both generators share: `Manifest::read(dir)` (throwing `Error` when it does not
/// read) with `objects` and `config_yaml`, `manifest.write(dir)`, and the generator's
/// `finishedObject(job)` / `processObject(job)` giving results with an `entry`. The caller adds
/// has_file, record and progress_suffix. `generator`, `jobs` and `manifest` must outlive the run.
template <typename Error, typename Manifest, typename Generator, typename Job>
auto generatorSteps(const Generator& generator, const std::vector<Job>& jobs, Manifest& manifest,
                    const std::string& out_dir) {
  using Entry = typename decltype(std::declval<Manifest>().objects)::value_type;
  using Result = decltype(generator.processObject(jobs.front()));
  ResumableSteps<Entry, Result> steps;
  steps.earlier_manifest =
      [out_dir]() -> std::optional<std::pair<std::string, std::vector<Entry>>> {
    try {
      Manifest earlier = Manifest::read(out_dir);
      return std::make_pair(std::move(earlier.config_yaml), std::move(earlier.objects));
    } catch (const Error&) {
      return std::nullopt;
    }
  };
  steps.finished = [&generator, &jobs](std::size_t i) -> std::optional<Entry> {
    if (auto done = generator.finishedObject(jobs[i])) return done->entry;
    return std::nullopt;
  };
  steps.process = [&generator, &jobs](std::size_t i) { return generator.processObject(jobs[i]); };
  steps.entry = [](const Result& r) { return r.entry; };
  steps.write_manifest = [&manifest, out_dir](const std::vector<Entry>& rows) {
    manifest.objects = rows;
    manifest.write(out_dir);
  };
  return steps;
}

template <typename Entry, typename Result>
ResumableRunResult<Entry> runResumable(const ResumableRunOptions& options,
                                       const ResumableSteps<Entry, Result>& steps) {
  namespace fs = std::filesystem;
  std::ostream& log = *options.log;
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = options.names.size();
  ResumableRunResult<Entry> out;

  // Resuming under another config would mix two datasets: say so (the files are kept).
  std::vector<Entry> earlier_entries;
  if (fs::exists(fs::path(options.out_dir) / "manifest.json")) {
    if (const auto earlier = steps.earlier_manifest()) {
      if (earlier->first != options.config_yaml) {
        log << "[" << options.tool << "] warning: " << options.out_dir
            << " was generated with another config; finished objects are kept as they are (use "
               "a new --out to regenerate)\n";
      }
      const std::set<std::string> covered(options.names.begin(), options.names.end());
      for (const Entry& e : earlier->second) {
        if (!covered.count(e.name) && steps.has_file(e)) earlier_entries.push_back(e);
      }
    }
  }

  out.entries.resize(n);
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < n; ++i) {
    if (auto done = steps.finished(i)) {
      out.entries[i] = std::move(done);
      ++out.skipped;
    } else {
      todo.push_back(i);
    }
  }

  std::mutex mutex;  // entries, counts, the manifest file
  const auto writeManifest = [&] {
    std::vector<Entry> rows = earlier_entries;
    for (const auto& e : out.entries) {
      if (e) rows.push_back(*e);
    }
    steps.write_manifest(rows);
  };
  writeManifest();

  report::ProgressBar bar(options.progress_label, n, "obj", /*per_minute=*/true, &log, 10.0,
                          out.skipped);
  core::parallelFor(todo.size(), options.jobs, [&](std::size_t k, std::size_t /*worker*/) {
    const std::size_t i = todo[k];
    std::optional<Result> result;
    std::string error;
    try {
      result = steps.process(i);
    } catch (const std::exception& e) {
      error = e.what();
    }
    std::lock_guard<std::mutex> lock(mutex);
    if (result) {
      out.entries[i] = steps.entry(*result);
      ++out.generated;
      steps.record(*result);
      try {
        writeManifest();
      } catch (const std::exception& e) {
        out.errors.push_back(std::string("manifest: ") + e.what());
      }
    } else {
      ++out.failed;
      out.errors.push_back(options.names[i] + ": " + error);
      log << "\n[" << options.tool << "] " << options.names[i] << " failed: " << error << std::endl;
    }
    bar.setSuffix(steps.progress_suffix(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
    bar.add();
  });
  bar.finish();
  writeManifest();
  return out;
}

/// --shard: the jobs of this shard (core::Shard::owns by name) among the run's first `limit`
/// (all when limit < 0; limit is then spent: set to -1), with <out_dir>/shard.json listing every
/// object of the run for the merge. The whole run when the shard is whole.
template <typename Job>
std::vector<Job> takeShard(std::vector<Job> jobs, int& limit, const core::Shard& shard,
                           const std::string& out_dir, const std::string& tool, std::ostream& log) {
  if (shard.isWhole()) return jobs;
  // --limit (and --split) choose the run's objects; the shard takes its share of them.
  if (limit >= 0 && jobs.size() > static_cast<std::size_t>(limit)) {
    jobs.resize(static_cast<std::size_t>(limit));
  }
  limit = -1;
  core::ShardRecord record{shard, {}};
  std::vector<Job> kept;
  for (Job& job : jobs) {
    record.items.push_back(job.name);
    if (shard.owns(job.name)) kept.push_back(std::move(job));
  }
  core::writeShardRecord(out_dir, record);
  log << "[" << tool << "] shard " << shard.str() << ": " << kept.size() << " of "
      << record.items.size() << " objects\n";
  return kept;
}

}  // namespace graspldm_ros::data
