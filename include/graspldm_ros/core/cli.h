// The command-line parser of every tool in src/tools/ and bench/ (CLI11 underneath), so that all
// of them behave the same:
//
// - `--help` (or -h) prints the tool's description and every option with its value name, its
//   default in [brackets] and a one-line description, and exits 0;
// - an unknown option, a missing value or a bad value prints "TOOL: <why>" naming the option
//   (numbers are checked as in cli_numbers.h: "--rounds: expected an integer, got 'ten'") and
//   exits 2;
// - the common flags have one name and one meaning everywhere: --jobs N (worker threads),
//   --out DIR, --config FILE (must exist), --resume, --seed S. An older name of an option stays
//   accepted as an alias, listed in --help as "alias of --jobs".
//
//   cli::Parser cli("declutter", "The clutter-removal benchmark.");
//   cli.add("--rounds", config.rounds, "rounds per seed", 1);
//   cli.jobs(threads, "torch threads").alias("--threads");
//   if (const auto exit = cli.parse(argc, argv)) return *exit;
//
// Values are stored when parse() runs, so a target keeps its value (the default shown in --help)
// when its option is not given. ROS-free; CLI11 is only included by src/core/cli.cpp.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "graspldm_ros/core/cli_numbers.h"
#include "graspldm_ros/core/shard.h"

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace graspldm_ros::core::cli {

class Parser;

/// One registered option, to refine after add(): `cli.add(...).required()`.
class Option {
 public:
  /// Parsing fails ("--model is required") when the option is not given; --help still works.
  Option& required();
  /// Replaces the default shown in --help (e.g. "from --config" for a config override).
  Option& defaultText(const std::string& text);
  /// The value's name in --help ("DIR", "FILE", "N").
  Option& valueName(const std::string& name);
  /// Accepts `name` as well, with the same value check; --help lists it as "alias of ...".
  Option& alias(const std::string& name);

 private:
  friend class Parser;
  Option(Parser* parser, CLI::Option* option, std::string name,
         std::function<void(const std::string&, const std::string&)> set, std::string value_name)
      : parser_(parser),
        option_(option),
        name_(std::move(name)),
        set_(std::move(set)),
        value_name_(std::move(value_name)) {}
  Parser* parser_;
  CLI::Option* option_;
  std::string name_;
  // (name as typed, value): stores the value or throws BadValue naming the option.
  std::function<void(const std::string&, const std::string&)> set_;
  std::string value_name_;
};

class Parser {
 public:
  /// `tool` is the program's name in messages, `description` a sentence or two for --help.
  Parser(std::string tool, std::string description);
  ~Parser();
  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;

  /// A text option.
  Option& add(const std::string& name, std::string& target, const std::string& help,
              const std::string& value_name = "TEXT");
  /// An integer option in [min, max] (decimal only, the whole value).
  Option& add(const std::string& name, int& target, const std::string& help,
              int min = std::numeric_limits<int>::min(), int max = std::numeric_limits<int>::max());
  Option& add(const std::string& name, long& target, const std::string& help,
              long min = std::numeric_limits<long>::min(),
              long max = std::numeric_limits<long>::max());
  /// A non-negative 64-bit integer option (seeds).
  Option& add(const std::string& name, std::uint64_t& target, const std::string& help);
  /// A finite number option in [min, max].
  Option& add(const std::string& name, double& target, const std::string& help,
              double min = -std::numeric_limits<double>::max(),
              double max = std::numeric_limits<double>::max());
  /// A repeatable text option: each occurrence appends its value.
  Option& add(const std::string& name, std::vector<std::string>& target, const std::string& help,
              const std::string& value_name = "TEXT");
  /// An option whose value `set` converts and stores (throw BadValue for a bad one);
  /// `default_text` is shown in --help.
  Option& add(const std::string& name, std::function<void(const std::string& value)> set,
              const std::string& help, const std::string& value_name,
              const std::string& default_text);
  /// A switch without a value: `target = value` when given.
  Option& flag(const std::string& name, bool& target, const std::string& help, bool value = true);
  /// A positional argument (in the order added).
  Option& positional(const std::string& name, std::string& target, const std::string& help);
  /// One or more positional arguments, the last ones of the command line (e.g. input folders).
  Option& positionals(const std::string& name, std::vector<std::string>& target,
                      const std::string& help);

  // ---- the common flags ----
  /// --jobs N: worker threads, at least 1.
  Option& jobs(int& target, const std::string& help = "worker threads");
  /// --out DIR.
  Option& out(std::string& target, const std::string& help);
  /// --config FILE: the file must exist.
  Option& config(std::string& target, const std::string& help);
  /// --resume: continue in an existing output folder.
  Option& resume(bool& target, const std::string& help);
  /// --shard K/N (or slurm): this process's share of the work (core/shard.h).
  Option& shard(Shard& target, const std::string& help);
  /// --seed S: a non-negative integer.
  Option& seed(std::uint64_t& target, const std::string& help = "random seed");

  /// Extra text printed at the end of --help (examples, notes).
  void footer(const std::string& text);

  /// Parses the command line and stores the values. Returns nothing when the tool should run
  /// on, or the exit status when it should stop: 0 after --help, 2 after an error (printed).
  std::optional<int> parse(int argc, const char* const* argv);
  std::optional<int> parse(const std::vector<std::string>& args);  ///< without the program name

  /// Prints "TOOL: message" and the --help hint; returns 2 (for checks after parse()).
  int fail(const std::string& message) const;
  /// The --help text.
  std::string help() const;

  /// The value given for `name` ("--config X" or "--config=X"), before parse(); for a tool
  /// whose other defaults come from that file.
  static std::optional<std::string> peek(int argc, const char* const* argv,
                                         const std::string& name);

 private:
  friend class Option;
  Option& remember(CLI::Option* option, const std::string& name,
                   std::function<void(const std::string&, const std::string&)> set,
                   const std::string& value_name);
  Option& addValue(const std::string& name, const std::string& help, const std::string& value_name,
                   const std::string& default_text,
                   std::function<void(const std::string&, const std::string&)> set,
                   bool repeatable = false);

  /// "unknown option '--x'" when arguments were left over by the last parse.
  std::optional<std::string> unknownArguments() const;

  std::string tool_;
  std::unique_ptr<CLI::App> app_;
  std::vector<std::unique_ptr<Option>> options_;
};

}  // namespace graspldm_ros::core::cli
