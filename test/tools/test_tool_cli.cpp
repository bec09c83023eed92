// Every tool's command line as a user meets it:
// - ToolHelp: `TOOL --help` exits 0 and lists every option the tool's source registers
//   (each "--name" string literal in it, and the common flags it adds through core/cli.h);
//   `TOOL --no-such-option` exits 2 naming the option.
// - QuickChecks: every shell block of README.md and docs/*.md marked as a quick check (a fenced
//   block opened with ```bash quick-check) runs with bash from the repository root after
//   scripts/env.sh, and must exit 0; a failure names the block's file:line. Every tool has its
//   --help among them.
// - InspectAssetsMesh: `inspect_assets --mesh` exits 0 with the diagnosis, repair and resting
//   poses of a broken mesh and 1 with the importer's reason for a file it cannot read.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../support/temp_dir.h"

#ifndef GRASPLDM_REPO_DIR
#error "GRASPLDM_REPO_DIR must be defined by the build"
#endif
#ifndef GRASPLDM_TOOL_DIR
#error "GRASPLDM_TOOL_DIR must be defined by the build"
#endif

namespace fs = std::filesystem;

namespace {

struct Tool {
  std::string name, source;  // source relative to the repository
};

void PrintTo(const Tool& tool, std::ostream* os) { *os << tool.name; }

const std::vector<Tool>& tools() {
  static const std::vector<Tool> all = {
      {"declutter", "src/tools/declutter.cpp"},
      {"evaluate_acronym", "src/tools/evaluate_acronym.cpp"},
      {"evaluate_trials", "src/tools/evaluate_trials.cpp"},
      {"evaluate_generator", "src/tools/evaluate_generator.cpp"},
      {"evaluate_planar", "src/tools/evaluate_planar.cpp"},
      {"generate_dataset", "src/tools/generate_dataset.cpp"},
      {"generate_planar_dataset", "src/tools/generate_planar_dataset.cpp"},
      {"inspect_assets", "src/tools/inspect_assets.cpp"},
      {"merge_dataset", "src/tools/merge_dataset.cpp"},
      {"merge_declutter", "src/tools/merge_declutter.cpp"},
      {"object_library_tool", "src/tools/object_library_tool.cpp"},
      {"plot_csv", "src/tools/plot_csv.cpp"},
      {"plot_grasp_maps", "src/tools/plot_grasp_maps.cpp"},
      {"sample_grasps", "src/tools/sample_grasps.cpp"},
      {"train", "src/tools/train.cpp"},
      {"train_critic", "src/tools/train_critic.cpp"},
      {"train_planar", "src/tools/train_planar.cpp"},
      {"bench_dataset", "bench/bench_dataset.cpp"},
      {"bench_generation", "bench/bench_generation.cpp"},
      {"bench_generator_service", "bench/bench_generator_service.cpp"},
      {"bench_grasp_trial", "bench/bench_grasp_trial.cpp"},
      {"bench_perception", "bench/bench_perception.cpp"},
      {"bench_planar_dataset", "bench/bench_planar_dataset.cpp"},
      {"bench_planar_image_grasps", "bench/bench_planar_image_grasps.cpp"},
      {"bench_planar", "bench/bench_planar.cpp"},
  };
  return all;
}

std::string readFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Exit status and output (stdout and stderr) of `command` run by /bin/sh.
std::pair<int, std::string> run(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return {-1, ""};
  char buffer[4096];
  while (std::fgets(buffer, sizeof(buffer), pipe)) out += buffer;
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// The option names a tool's source registers.
std::set<std::string> registeredOptions(const std::string& source) {
  std::set<std::string> names;
  static const std::regex literal("\"(--[a-z][a-z0-9_-]*[a-z0-9])\"");
  for (std::sregex_iterator it(source.begin(), source.end(), literal), end; it != end; ++it) {
    names.insert((*it)[1]);
  }
  // Positional arguments, by name.
  static const std::regex positional("cli\\.positional\\(\"([A-Za-z_.]+)\"");
  for (std::sregex_iterator it(source.begin(), source.end(), positional), end; it != end; ++it) {
    names.insert((*it)[1]);
  }
  // The common flags of core/cli.h, added without a literal.
  for (const char* common : {"jobs", "out", "config", "resume", "seed"}) {
    if (source.find(std::string("cli.") + common + "(") != std::string::npos)
      names.insert(std::string("--") + common);
  }
  return names;
}

class ToolHelp : public testing::TestWithParam<Tool> {};

TEST_P(ToolHelp, ListsEveryOptionAndRejectsUnknownOnes) {
  const Tool& tool = GetParam();
  const fs::path binary = fs::path(GRASPLDM_TOOL_DIR) / tool.name;
  if (!fs::exists(binary)) GTEST_SKIP() << binary << " is not part of this build";
  const auto [status, help] = run(quote(binary.string()) + " --help");
  EXPECT_EQ(status, 0) << help;
  EXPECT_NE(help.find("-h,--help"), std::string::npos) << help;
  const std::set<std::string> options =
      registeredOptions(readFile(fs::path(GRASPLDM_REPO_DIR) / tool.source));
  EXPECT_FALSE(options.empty()) << tool.source;
  for (const std::string& option : options) {
    const std::string escaped = std::regex_replace(option, std::regex("\\."), "\\.");
    EXPECT_TRUE(std::regex_search(
        help, std::regex("(^|[ ,])" + escaped + "([ =,]|$)", std::regex::multiline)))
        << tool.name << " --help does not list " << option << ":\n"
        << help;
  }
  const auto [bad_status, bad] = run(quote(binary.string()) + " --no-such-option");
  EXPECT_EQ(bad_status, 2) << bad;
  EXPECT_NE(bad.find(tool.name + ": "), std::string::npos) << bad;
  EXPECT_NE(bad.find("'--no-such-option'"), std::string::npos) << bad;
}

INSTANTIATE_TEST_SUITE_P(Tools, ToolHelp, testing::ValuesIn(tools()),
                         [](const testing::TestParamInfo<Tool>& info) { return info.param.name; });

// ---- quick checks of the docs ----

struct Block {
  std::string file;  // relative to the repository
  int line = 0;      // of the opening fence
  std::string script;
  std::string where() const { return file + ":" + std::to_string(line); }
};

void PrintTo(const Block& block, std::ostream* os) { *os << block.where(); }

/// The ```bash quick-check blocks of README.md and docs/*.md, in file order.
std::vector<Block> quickChecks() {
  std::vector<fs::path> files = {fs::path(GRASPLDM_REPO_DIR) / "README.md"};
  std::vector<fs::path> docs;
  for (const auto& entry : fs::directory_iterator(fs::path(GRASPLDM_REPO_DIR) / "docs")) {
    if (entry.path().extension() == ".md") docs.push_back(entry.path());
  }
  std::sort(docs.begin(), docs.end());
  files.insert(files.end(), docs.begin(), docs.end());
  std::vector<Block> blocks;
  static const std::regex opening("^\\s*```bash\\s+quick-check\\s*$");
  for (const fs::path& path : files) {
    std::ifstream in(path);
    std::string line;
    int number = 0;
    Block* open = nullptr;
    while (std::getline(in, line)) {
      ++number;
      if (open) {
        if (line.find("```") != std::string::npos &&
            line.find_first_not_of(" `") == std::string::npos) {
          open = nullptr;
        } else {
          open->script += line + "\n";
        }
      } else if (std::regex_match(line, opening)) {
        blocks.push_back({fs::relative(path, GRASPLDM_REPO_DIR).string(), number, ""});
        open = &blocks.back();
      }
    }
  }
  return blocks;
}

class QuickChecks : public testing::TestWithParam<Block> {};

TEST_P(QuickChecks, Runs) {
  const Block& block = GetParam();
  const std::string command =
      "cd " + quote(GRASPLDM_REPO_DIR) + " && bash -c " +
      quote("set -eo pipefail; source scripts/env.sh >/dev/null; set -x\n" + block.script);
  const auto [status, out] = run(command);
  EXPECT_EQ(status, 0) << block.where() << ": the quick check failed (exit " << status << "):\n"
                       << block.script << "---- output ----\n"
                       << (out.size() > 6000 ? "..." + out.substr(out.size() - 6000) : out);
}

INSTANTIATE_TEST_SUITE_P(Docs, QuickChecks, testing::ValuesIn(quickChecks()),
                         [](const testing::TestParamInfo<Block>& info) {
                           std::string name =
                               info.param.file + "_" + std::to_string(info.param.line);
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

TEST(QuickChecks, EveryToolsHelpIsAQuickCheck) {
  std::string all;
  for (const Block& b : quickChecks()) all += b.script;
  for (const Tool& tool : tools()) {
    EXPECT_TRUE(std::regex_search(all, std::regex("(^|[\\s/])" + tool.name + " --help")))
        << "no quick-check block runs `" << tool.name << " --help`";
  }
}

TEST(InspectAssetsMesh, DiagnosesAnOpenMeshAndRejectsGarbage) {
  const fs::path binary = fs::path(GRASPLDM_TOOL_DIR) / "inspect_assets";
  if (!fs::exists(binary)) GTEST_SKIP() << binary << " is not part of this build";
  graspldm_ros::test_support::TempDir dir;
  {
    // A tetrahedron in millimetres without its base: open, and 50 m wide in metres.
    std::ofstream obj(dir.file("open.obj"));
    obj << "v 0 0 0\nv 50 0 0\nv 0 50 0\nv 0 0 50\nf 1 3 4\nf 1 4 2\nf 2 4 3\n";
  }
  const auto [status, out] = run(quote(binary.string()) + " --mesh " + quote(dir.file("open.obj")));
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("open edges: 3 boundary, 0 non-manifold"), std::string::npos) << out;
  EXPECT_NE(out.find("scale 0.001?"), std::string::npos) << out;
  EXPECT_NE(out.find("verdict: physics-only: not watertight"), std::string::npos) << out;
  // The repair on load closes it (one triangle) and takes it as millimetres; upright, the
  // tetrahedron stands on its base.
  EXPECT_NE(out.find("Repair on load\n  rescaled by 0.001"), std::string::npos) << out;
  EXPECT_NE(out.find("  filled 1 hole (3 edges)\n"), std::string::npos) << out;
  EXPECT_NE(out.find("    verdict: ok: closed"), std::string::npos) << out;
  EXPECT_NE(out.find("Resting poses: 4 of 4 hull faces"), std::string::npos) << out;
  EXPECT_NE(out.find("face-down normal (0.000, 0.000, -1.000)  COM height 0.0125 m  tips at "
                     "45.0 deg  (upright)"),
            std::string::npos)
      << out;
  const auto [scaled_status, scaled] =
      run(quote(binary.string()) + " --mesh " + quote(dir.file("open.obj")) + " --scale 0.001");
  EXPECT_EQ(scaled_status, 0) << scaled;
  EXPECT_EQ(scaled.find("scale 0.001?"), std::string::npos) << scaled;
  EXPECT_EQ(scaled.find("rescaled"), std::string::npos) << scaled;

  std::ofstream(dir.file("garbage.ply")) << "not a mesh\n";
  const auto [bad_status, bad] =
      run(quote(binary.string()) + " --mesh " + quote(dir.file("garbage.ply")));
  EXPECT_EQ(bad_status, 1) << bad;
  EXPECT_NE(bad.find("importer: "), std::string::npos) << bad;  // MeshError::detail()
}

}  // namespace
