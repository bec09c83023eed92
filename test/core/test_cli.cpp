// The tools' command-line parser (core/cli.h): defaults, values, the common flags, aliases,
// and the errors (exit 2, the option named) and --help (exit 0, every option with its default).
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "../support/temp_dir.h"
#include "graspldm_ros/core/cli.h"

namespace cli = graspldm_ros::core::cli;

namespace {

/// The options of a small tool, with their defaults.
struct Tool {
  int rounds = 10;
  double temperature = 0.5;
  std::string method = "baseline", out, config;
  std::uint64_t seed = 7;
  int jobs = 1;
  long offset = 0;
  bool resume = false, critic = true;
  std::vector<std::string> files;
  std::string input;

  void on(cli::Parser& p) {
    p.add("--rounds", rounds, "rounds per seed", 1);
    p.add("--temperature", temperature, "noise scale", 0.0);
    p.add("--method", method, "grasp source", "ldm|baseline");
    p.add("--offset", offset, "first grasp", 0L);
    p.out(out, "output folder");
    p.config(config, "config file");
    p.seed(seed);
    p.jobs(jobs).alias("--threads");
    p.resume(resume, "continue in --out");
    p.flag("--no-critic", critic, "rank without the critic", false);
    p.add("--file", files, "an input file", "FILE");
    p.positional("INPUT", input, "input");
  }
};

struct Outcome {
  std::optional<int> exit;
  std::string out, err;
};

Outcome parse(const std::vector<std::string>& args, Tool* tool = nullptr) {
  cli::Parser p("tool", "A tool for the tests.");
  Tool local;
  local.on(p);
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  Outcome r;
  r.exit = p.parse(args);
  r.out = testing::internal::GetCapturedStdout();
  r.err = testing::internal::GetCapturedStderr();
  if (tool) *tool = local;
  return r;
}

std::string help() {
  cli::Parser p("tool", "A tool for the tests.");
  Tool t;
  t.on(p);
  return p.help();
}

}  // namespace

TEST(CliParser, OptionsNotGivenKeepTheirDefaults) {
  cli::Parser p("tool", "");
  Tool t;
  t.on(p);
  EXPECT_FALSE(p.parse(std::vector<std::string>{}).has_value());
  EXPECT_EQ(t.rounds, 10);
  EXPECT_DOUBLE_EQ(t.temperature, 0.5);
  EXPECT_EQ(t.method, "baseline");
  EXPECT_EQ(t.seed, 7u);
  EXPECT_EQ(t.jobs, 1);
  EXPECT_FALSE(t.resume);
  EXPECT_TRUE(t.critic);
  EXPECT_TRUE(t.files.empty());
}

TEST(CliParser, GivenValuesAreStored) {
  Tool t;
  const Outcome r = parse({"--rounds",    "3",      "--temperature=0.25",
                           "--method",    "ldm",    "--out",
                           "/tmp/x",      "--seed", "42",
                           "--jobs",      "4",      "--resume",
                           "--no-critic", "--file", "a",
                           "--file",      "b",      "--offset",
                           "5",           "in.h5"},
                          &t);
  EXPECT_FALSE(r.exit.has_value()) << r.err;
  EXPECT_EQ(t.rounds, 3);
  EXPECT_DOUBLE_EQ(t.temperature, 0.25);
  EXPECT_EQ(t.method, "ldm");
  EXPECT_EQ(t.out, "/tmp/x");
  EXPECT_EQ(t.seed, 42u);
  EXPECT_EQ(t.jobs, 4);
  EXPECT_EQ(t.offset, 5);
  EXPECT_TRUE(t.resume);
  EXPECT_FALSE(t.critic);
  EXPECT_EQ(t.files, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(t.input, "in.h5");
}

TEST(CliParser, TheLastOccurrenceWins) {
  Tool t;
  const Outcome r = parse({"--rounds", "3", "--rounds", "5"}, &t);
  EXPECT_FALSE(r.exit.has_value()) << r.err;
  EXPECT_EQ(t.rounds, 5);
}

TEST(CliParser, AnAliasSetsTheSameValueAndIsNamedInItsErrors) {
  Tool t;
  Outcome r = parse({"--threads", "3"}, &t);
  EXPECT_FALSE(r.exit.has_value()) << r.err;
  EXPECT_EQ(t.jobs, 3);
  r = parse({"--threads", "-3"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.err.find("tool: --threads: must be at least 1, got '-3'"), std::string::npos)
      << r.err;
  r = parse({"--jobs", "0"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.err.find("tool: --jobs: must be at least 1, got '0'"), std::string::npos) << r.err;
}

TEST(CliParser, UnknownOptionsExitTwoNamingThem) {
  const Outcome r = parse({"--rounds", "3", "--bogus", "1"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.err.find("tool: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'--bogus'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--help"), std::string::npos) << r.err;
}

TEST(CliParser, BadNumbersExitTwoNamingOptionAndValue) {
  Outcome r = parse({"--rounds", "ten"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.err.find("tool: --rounds: expected an integer, got 'ten'"), std::string::npos)
      << r.err;
  r = parse({"--rounds", "1.5"});
  EXPECT_NE(r.err.find("--rounds: expected an integer, got '1.5'"), std::string::npos) << r.err;
  r = parse({"--rounds=0x10"});
  EXPECT_NE(r.err.find("--rounds: expected an integer, got '0x10'"), std::string::npos) << r.err;
  r = parse({"--rounds", "0"});
  EXPECT_NE(r.err.find("--rounds: must be at least 1, got '0'"), std::string::npos) << r.err;
  r = parse({"--temperature", "warm"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.err.find("--temperature: expected a number, got 'warm'"), std::string::npos) << r.err;
  r = parse({"--seed", "-1"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.err.find("--seed: expected a non-negative integer, got '-1'"), std::string::npos)
      << r.err;
  r = parse({"--offset", "-2"});
  EXPECT_NE(r.err.find("--offset: must be at least 0, got '-2'"), std::string::npos) << r.err;
}

TEST(CliParser, AMissingValueIsAnError) {
  const Outcome r = parse({"--rounds"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.err.find("--rounds"), std::string::npos) << r.err;
}

TEST(CliParser, ConfigMustNameAnExistingFile) {
  Outcome r = parse({"--config", "/nonexistent/x.yaml"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.err.find("--config: no such file '/nonexistent/x.yaml'"), std::string::npos) << r.err;
  graspldm_ros::test_support::TempDir dir("cli");
  const std::string file = dir.file("c.yaml");
  { std::ofstream(file) << "a: 1\n"; }
  Tool t;
  r = parse({"--config", file}, &t);
  EXPECT_FALSE(r.exit.has_value()) << r.err;
  EXPECT_EQ(t.config, file);
}

TEST(CliParser, RequiredOptionsAreErrorsWhenMissingButNotForHelp) {
  std::string model;
  cli::Parser p("tool", "");
  p.add("--model", model, "model folder", "DIR").required();
  testing::internal::CaptureStderr();
  EXPECT_EQ(p.parse(std::vector<std::string>{}), 2);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("--model is required"), std::string::npos) << err;
  cli::Parser q("tool", "");
  q.add("--model", model, "model folder", "DIR").required();
  testing::internal::CaptureStdout();
  EXPECT_EQ(q.parse(std::vector<std::string>{"--help"}), 0);
  EXPECT_NE(testing::internal::GetCapturedStdout().find("--model DIR (required)"),
            std::string::npos);
}

TEST(CliParser, HelpListsEveryOptionWithItsDefaultAndExitsZero) {
  const Outcome r = parse({"--help"});
  EXPECT_EQ(r.exit, 0);
  EXPECT_EQ(r.out, help());
  const std::string h = r.out;
  EXPECT_NE(h.find("A tool for the tests."), std::string::npos) << h;
  for (const char* line : {"--rounds N",
                           "rounds per seed (default: 10)",
                           "--temperature X",
                           "noise scale (default: 0.5)",
                           "--method ldm|baseline",
                           "grasp source (default: baseline)",
                           "--out DIR",
                           "--config FILE",
                           "--seed N",
                           "random seed (default: 7)",
                           "--jobs N",
                           "worker threads (default: 1)",
                           "--threads N",
                           "alias of --jobs",
                           "--resume",
                           "continue in --out",
                           "--no-critic",
                           "--file FILE",
                           "(repeatable)",
                           "--offset N",
                           "first grasp (default: 0)",
                           "INPUT",
                           "-h,--help"}) {
    EXPECT_NE(h.find(line), std::string::npos) << "'" << line << "' missing in\n" << h;
  }
  EXPECT_EQ(parse({"-h"}).exit, 0);
}

TEST(CliParser, DefaultTextReplacesTheShownDefault) {
  int steps = -1;
  cli::Parser p("tool", "");
  p.add("--steps", steps, "training steps", 0).defaultText("from --config");
  const std::string h = p.help();
  EXPECT_NE(h.find("training steps (default: from --config)"), std::string::npos) << h;
  EXPECT_EQ(h.find("default: -1"), std::string::npos) << h;
}

TEST(CliParser, FailPrintsTheToolAndReturnsTwo) {
  cli::Parser p("tool", "");
  testing::internal::CaptureStderr();
  EXPECT_EQ(p.fail("--method ldm needs --model DIR"), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("tool: --method ldm needs --model DIR"),
            std::string::npos);
}

TEST(CliParser, PeekFindsAValueBeforeParsing) {
  const char* argv[] = {"tool", "--rounds", "3", "--config", "a.yaml", "--config=b.yaml"};
  EXPECT_EQ(cli::Parser::peek(6, argv, "--config"), std::optional<std::string>("b.yaml"));
  EXPECT_EQ(cli::Parser::peek(3, argv, "--config"), std::nullopt);
  EXPECT_EQ(cli::Parser::peek(5, argv, "--config"), std::optional<std::string>("a.yaml"));
}

TEST(CliParser, PositionalListTakesEveryTrailingArgument) {
  cli::Parser p("merge", "");
  std::string out;
  std::vector<std::string> folders;
  p.out(out, "merged folder");
  p.positionals("FOLDER", folders, "inputs");
  ASSERT_FALSE(p.parse({"--out", "m", "a", "b", "c"}).has_value());
  EXPECT_EQ(out, "m");
  EXPECT_EQ(folders, (std::vector<std::string>{"a", "b", "c"}));
  cli::Parser q("merge", "");
  std::vector<std::string> only;
  q.positionals("FOLDER", only, "inputs");
  ASSERT_FALSE(q.parse({"x"}).has_value());
  EXPECT_EQ(only, (std::vector<std::string>{"x"}));
}
