// The strict YAML config reader (core/yaml_util.h) and the command-line number helper
// (core/cli_numbers.h) that every config parser and tool uses.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "graspldm_ros/core/cli_numbers.h"
#include "graspldm_ros/core/yaml_util.h"
#include "../support/temp_dir.h"

namespace {

namespace yaml = graspldm_ros::core::yaml;
namespace test_support = graspldm_ros::test_support;
namespace cli = graspldm_ros::core::cli;

struct TestError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
using Map = yaml::Map<TestError>;

/// The message of the TestError `parse` throws, or "(no error)".
template <typename F>
std::string errorOf(F parse) {
  try {
    parse();
  } catch (const TestError& e) {
    return e.what();
  }
  return "(no error)";
}

/// A small parser in the style of the project's: a flat-or-sectioned `world`, a nested
/// `layers.vae`, a list of `phases` and a free `training` map.
struct Parsed {
  int rounds = 1;
  double time_step = 0.01;
  bool table = false;
  std::string name = "default";
  std::vector<int> widths;
  int hidden = 0;
  std::vector<std::string> phases;
  std::size_t provenance = 0;
};

Parsed parse(Map root) {
  Parsed p;
  root.read("rounds", p.rounds);
  root.read("name", p.name);
  root.read("widths", p.widths);
  Map world = root.sectionOr("world");
  world.read("time_step", p.time_step);
  world.read("with_table", p.table);
  if (root.has("layers")) {
    Map vae = root.section("layers").section("vae");
    vae.read("hidden", p.hidden);
  }
  for (Map& phase : root.list("phases")) p.phases.push_back(phase.get<std::string>("type"));
  if (const YAML::Node t = root.value("training")) p.provenance = t.size();
  root.finish();
  return p;
}

Parsed parseString(const std::string& text) { return parse(Map::loadString(text, "test config")); }
std::string errorOfString(const std::string& text) {
  return errorOf([&] { parseString(text); });
}

TEST(StrictYaml, ReadsKnownKeysAndKeepsDefaults) {
  const Parsed p = parseString(
      "rounds: 5\nname: no\nwidths: [1, 2, 3]\nworld: {time_step: 1, with_table: yes}\n"
      "layers:\n  vae:\n    hidden: 64\nphases: [{type: close}, {type: shake}]\n"
      "training: {anything: goes, nested: {a: 1}}\n");
  EXPECT_EQ(p.rounds, 5);
  EXPECT_EQ(p.name, "no");  // a string key takes any scalar
  EXPECT_EQ(p.widths, (std::vector<int>{1, 2, 3}));
  EXPECT_DOUBLE_EQ(p.time_step, 1.0);  // an integer is a number
  EXPECT_TRUE(p.table);
  EXPECT_EQ(p.hidden, 64);
  EXPECT_EQ(p.phases, (std::vector<std::string>{"close", "shake"}));
  EXPECT_EQ(p.provenance, 2u);  // free keys
  // Sections may be left out, their keys written at the top level.
  EXPECT_DOUBLE_EQ(parseString("time_step: 0.5\n").time_step, 0.5);
  // An empty document is an empty map: every default.
  EXPECT_EQ(parseString("").rounds, 1);
  EXPECT_EQ(parseString("# only a comment\n").name, "default");
}

TEST(StrictYaml, UnknownKeysNameFileKeyPathLineAndTheClosestKey) {
  EXPECT_EQ(errorOfString("rounds: 2\nroundz: 3\n"),
            "test config (string):2: unknown key 'roundz' (did you mean 'rounds'?)");
  EXPECT_EQ(errorOfString("rounds: 2\nlayers:\n  vae:\n    hiden: 3\n"),
            "test config (string):4: unknown key 'layers.vae.hiden' (did you mean 'hidden'?)");
  EXPECT_EQ(errorOfString("world: {time_stpe: 3}\n"),
            "test config (string):1: unknown key 'world.time_stpe' (did you mean 'time_step'?)");
  EXPECT_EQ(errorOfString("phases:\n  - {type: close}\n  - {type: close, tipe: hold}\n"),
            "test config (string):3: unknown key 'phases[1].tipe' (did you mean 'type'?)");
  // A required key that is missing points at the likely typo.
  EXPECT_EQ(errorOfString("phases:\n  - {typ: close}\n"),
            "test config (string):2: missing key 'phases[0].type' ('typ' a typo of it?)");
  // Nothing close: no suggestion.
  EXPECT_EQ(errorOfString("colour: red\n"), "test config (string):1: unknown key 'colour'");
  // With the section present, its keys are no longer top-level keys.
  EXPECT_NE(
      errorOfString("world: {with_table: true}\ntime_step: 2\n").find("unknown key 'time_step'"),
      std::string::npos);
  // Several: the first by line, the others listed.
  EXPECT_EQ(errorOfString("layers: {vae: {hiden: 1}}\nroundz: 1\n"),
            "test config (string):1: unknown key 'layers.vae.hiden' (did you mean 'hidden'?) "
            "(1 more: roundz)");
}

TEST(StrictYaml, WrongTypesNameKeyAndLine) {
  EXPECT_EQ(errorOfString("name: x\nrounds: ten\n"),
            "test config (string):2: 'rounds' must be an integer, got 'ten'");
  for (const char* bad : {"12x", "1.5", "0x10", "''", "[1]", "{a: 1}"}) {
    EXPECT_NE(errorOfString(std::string("rounds: ") + bad).find("'rounds' must be an integer"),
              std::string::npos)
        << bad;
  }
  EXPECT_NE(errorOfString("rounds: 99999999999").find("out of range"), std::string::npos);
  EXPECT_EQ(parseString("rounds: 010").rounds, 10);  // decimal, not octal
  EXPECT_EQ(parseString("rounds: -3").rounds, -3);
  EXPECT_EQ(errorOfString("world:\n  time_step: fast\n"),
            "test config (string):2: 'world.time_step' must be a number, got 'fast'");
  EXPECT_EQ(errorOfString("with_table: 1\n"),
            "test config (string):1: 'with_table' must be true or false, got '1'");
  EXPECT_EQ(errorOfString("name: {first: a}\n"),
            "test config (string):1: 'name' must be a string, got a map");
  EXPECT_EQ(errorOfString("widths: [1, two]\n"),
            "test config (string):1: 'widths[1]' must be an integer, got 'two'");
  EXPECT_EQ(errorOfString("widths: 3\n"),
            "test config (string):1: 'widths' must be a list, got '3'");
  EXPECT_EQ(errorOfString("layers: 3\n"),
            "test config (string):1: 'layers' must be a map, got '3'");
  EXPECT_EQ(errorOfString("phases: {type: close}\n"),
            "test config (string):1: 'phases' must be a list, got a map");
  EXPECT_EQ(errorOfString("phases: [{name: x}]\n"),
            "test config (string):1: missing key 'phases[0].type'");
  EXPECT_EQ(errorOfString("[1, 2]\n"),
            "test config (string):1: the top level must be a map, got a list");
  // Unsigned: no wrap-round of a negative value.
  std::uint32_t seed = 0;
  EXPECT_NE(errorOf([&] {
              Map::loadString("seed: -1", "t").read("seed", seed);
            }).find("'seed' must be a non-negative integer, got '-1'"),
            std::string::npos);
}

TEST(StrictYaml, FilesMissingOrInvalidAreErrorsNamingThePath) {
  EXPECT_EQ(errorOf([] { Map::loadFile("/nonexistent/config.yaml", "test config"); }),
            "test config /nonexistent/config.yaml: cannot read the file (missing or unreadable)");
  test_support::TempDir dir("strict_yaml");
  std::ofstream(dir.file("bad.yaml")) << "rounds: 1\nwidths: [1, 2\n";
  const std::string bad = errorOf([&] { Map::loadFile(dir.file("bad.yaml"), "test config"); });
  EXPECT_EQ(bad.rfind("test config " + dir.file("bad.yaml") + ":", 0), 0u) << bad;
  EXPECT_NE(bad.find("not valid YAML"), std::string::npos) << bad;
  std::ofstream(dir.file("typo.yaml")) << "# a comment\nrounds: 1\n\nworld:\n  with_tabel: true\n";
  EXPECT_EQ(errorOf([&] { parse(Map::loadFile(dir.file("typo.yaml"), "test config")); }),
            "test config " + dir.file("typo.yaml") +
                ":5: unknown key 'world.with_tabel' (did you mean 'with_table'?)");
}

TEST(StrictYaml, ClosestKeyOnlySuggestsNearNames) {
  const std::set<std::string> known = {"hidden", "latent", "encoder_blocks", "decoder_blocks"};
  EXPECT_EQ(yaml::closestKey("hiden", known), "hidden");
  EXPECT_EQ(yaml::closestKey("encoder_block", known), "encoder_blocks");
  EXPECT_EQ(yaml::closestKey("decoder_blokcs", known), "decoder_blocks");
  EXPECT_EQ(yaml::closestKey("colour", known), "");
  EXPECT_EQ(yaml::closestKey("x", {"y"}), "y");            // one edit is always near enough
  EXPECT_EQ(yaml::closestKey("latnet", known), "latent");  // a swap counts once
  EXPECT_EQ(yaml::editDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(yaml::editDistance("wrold", "world"), 1u);
}

// ---- command-line numbers ----------------------------------------------------------------------

std::string cliError(const std::function<void()>& f) {
  try {
    f();
  } catch (const cli::BadValue& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CliNumbers, ParsesWholeValuesInRange) {
  EXPECT_EQ(cli::parseInt("--rounds", "12"), 12);
  EXPECT_EQ(cli::parseInt("--offset", "-3"), -3);
  EXPECT_EQ(cli::parseInt("--rounds", "+4", 1), 4);
  EXPECT_EQ(cli::parseInteger("--limit", "5000000000"), 5000000000LL);
  EXPECT_EQ(cli::parseUint64("--seed", "18446744073709551615"), 18446744073709551615ULL);
  EXPECT_DOUBLE_EQ(cli::parseDouble("--temperature", "0.5"), 0.5);
  EXPECT_DOUBLE_EQ(cli::parseDouble("--temperature", "1e-3", 0.0), 1e-3);
}

TEST(CliNumbers, BadValuesNameTheOptionAndTheValue) {
  EXPECT_EQ(cliError([] { cli::parseInt("--rounds", "ten"); }),
            "--rounds: expected an integer, got 'ten'");
  EXPECT_EQ(cliError([] { cli::parseInt("--rounds", "12x"); }),
            "--rounds: expected an integer, got '12x'");
  EXPECT_EQ(cliError([] { cli::parseInt("--rounds", "1.5"); }),
            "--rounds: expected an integer, got '1.5'");
  EXPECT_EQ(cliError([] { cli::parseInt("--rounds", ""); }),
            "--rounds: expected an integer, got ''");
  EXPECT_EQ(cliError([] { cli::parseInt("--rounds", " 5"); }),
            "--rounds: expected an integer, got ' 5'");
  EXPECT_EQ(cliError([] { cli::parseInt("--jobs", "-3", 1); }),
            "--jobs: must be at least 1, got '-3'");
  EXPECT_EQ(cliError([] { cli::parseInt("--jobs", "3000000000"); }),
            "--jobs: must be at most 2147483647, got '3000000000'");
  EXPECT_EQ(cliError([] { cli::parseInteger("--limit", "99999999999999999999"); }),
            "--limit: out of range, got '99999999999999999999'");
  EXPECT_EQ(cliError([] { cli::parseUint64("--seed", "-1"); }),
            "--seed: expected a non-negative integer, got '-1'");
  EXPECT_EQ(cliError([] { cli::parseDouble("--temperature", "warm"); }),
            "--temperature: expected a number, got 'warm'");
  EXPECT_EQ(cliError([] { cli::parseDouble("--temperature", "nan"); }),
            "--temperature: expected a number, got 'nan'");
  EXPECT_EQ(cliError([] { cli::parseDouble("--temperature", "-1", 0.0); }),
            "--temperature: must be at least 0, got '-1'");
  EXPECT_EQ(cliError([] { cli::requireFile("--config", "/nonexistent/declutter.yaml"); }),
            "--config: no such file '/nonexistent/declutter.yaml'");
  test_support::TempDir dir("cli_numbers");
  std::ofstream(dir.file("c.yaml")) << "a: 1\n";
  EXPECT_EQ(cli::requireFile("--config", dir.file("c.yaml")), dir.file("c.yaml"));
  EXPECT_EQ(cliError([&] { cli::requireFile("--config", dir.path().string()); }),
            "--config: no such file '" + dir.path().string() + "'");  // a folder is not a config
}

}  // namespace
