#include "graspldm_ros/core/cli.h"

#include <CLI/CLI.hpp>

#include <iostream>
#include <sstream>
#include <utility>

namespace graspldm_ros::core::cli {

namespace {

std::string text(long long v) { return std::to_string(v); }
std::string text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// "rounds per seed (default: 10)"; nothing added without a default.
std::string describe(const std::string& help, const std::string& default_text) {
  return default_text.empty() ? help : help + " (default: " + default_text + ")";
}

}  // namespace

Option& Option::required() {
  option_->required();
  option_->option_text(option_->get_positional() ? "(required)" : value_name_ + " (required)");
  return *this;
}

Option& Option::defaultText(const std::string& text) {
  const std::string& help = option_->get_description();
  // Replaces a default added by add().
  const std::string base = help.substr(0, help.rfind(" (default: "));
  option_->description(describe(base, text));
  return *this;
}

Option& Option::valueName(const std::string& name) {
  value_name_ = name;
  if (option_->get_type_size() != 0)
    option_->option_text(name + (option_->get_required() ? " (required)" : ""));
  return *this;
}

Option& Option::alias(const std::string& name) {
  CLI::Option* alias = nullptr;
  auto set = set_;
  if (option_->get_type_size() == 0) {
    alias = parser_->app_->add_flag_callback(
        name, [set, name] { set(name, ""); }, "alias of " + name_);
  } else {
    alias = parser_->app_->add_option(
        name,
        [set, name](const CLI::results_t& values) {
          set(name, values.back());
          return true;
        },
        "alias of " + name_);
    alias->type_size(1)->expected(1)->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    alias->option_text(value_name_);
  }
  alias->excludes(option_);
  return *this;
}

Parser::Parser(std::string tool, std::string description)
    : tool_(std::move(tool)), app_(std::make_unique<CLI::App>(std::move(description), tool_)) {
  app_->get_formatter()->column_width(32);
  app_->set_help_flag("-h,--help", "print this help and exit");
}

Parser::~Parser() = default;

Option& Parser::remember(CLI::Option* option, const std::string& name,
                         std::function<void(const std::string&, const std::string&)> set,
                         const std::string& value_name) {
  options_.push_back(
      std::unique_ptr<Option>(new Option(this, option, name, std::move(set), value_name)));
  return *options_.back();
}

Option& Parser::addValue(const std::string& name, const std::string& help,
                         const std::string& value_name, const std::string& default_text,
                         std::function<void(const std::string&, const std::string&)> set,
                         bool repeatable) {
  CLI::Option* option = app_->add_option(
      name,
      [set, name, repeatable](const CLI::results_t& values) {
        if (repeatable) {
          for (const std::string& v : values) set(name, v);
        } else {
          set(name, values.back());
        }
        return true;
      },
      describe(help, default_text));
  option->type_size(1)->expected(1);
  option->multi_option_policy(repeatable ? CLI::MultiOptionPolicy::TakeAll
                                         : CLI::MultiOptionPolicy::TakeLast);
  option->option_text(value_name);
  return remember(option, name, std::move(set), value_name);
}

Option& Parser::add(const std::string& name, std::string& target, const std::string& help,
                    const std::string& value_name) {
  return addValue(name, help, value_name, target,
                  [&target](const std::string&, const std::string& v) { target = v; });
}

Option& Parser::add(const std::string& name, int& target, const std::string& help, int min,
                    int max) {
  return addValue(name, help, "N", text(static_cast<long long>(target)),
                  [&target, min, max](const std::string& as, const std::string& v) {
                    target = parseInt(as, v, min, max);
                  });
}

Option& Parser::add(const std::string& name, long& target, const std::string& help, long min,
                    long max) {
  return addValue(name, help, "N", text(static_cast<long long>(target)),
                  [&target, min, max](const std::string& as, const std::string& v) {
                    target = static_cast<long>(parseInteger(as, v, min, max));
                  });
}

Option& Parser::add(const std::string& name, std::uint64_t& target, const std::string& help) {
  return addValue(
      name, help, "N", std::to_string(target),
      [&target](const std::string& as, const std::string& v) { target = parseUint64(as, v); });
}

Option& Parser::add(const std::string& name, double& target, const std::string& help, double min,
                    double max) {
  return addValue(name, help, "X", text(target),
                  [&target, min, max](const std::string& as, const std::string& v) {
                    target = parseDouble(as, v, min, max);
                  });
}

Option& Parser::add(const std::string& name, std::vector<std::string>& target,
                    const std::string& help, const std::string& value_name) {
  std::string defaults;
  for (const std::string& v : target) defaults += (defaults.empty() ? "" : " ") + v;
  // Given values replace the defaults (the first occurrence clears them).
  auto cleared = std::make_shared<bool>(false);
  return addValue(
      name, help + " (repeatable)", value_name, defaults,
      [&target, cleared](const std::string&, const std::string& v) {
        if (!*cleared) target.clear(), *cleared = true;
        target.push_back(v);
      },
      true);
}

Option& Parser::add(const std::string& name, std::function<void(const std::string&)> set,
                    const std::string& help, const std::string& value_name,
                    const std::string& default_text) {
  return addValue(name, help, value_name, default_text,
                  [set = std::move(set)](const std::string&, const std::string& v) { set(v); });
}

Option& Parser::flag(const std::string& name, bool& target, const std::string& help, bool value) {
  auto set = [&target, value](const std::string&, const std::string&) { target = value; };
  CLI::Option* option = app_->add_flag_callback(
      name, [set] { set("", ""); }, help);
  return remember(option, name, set, "");
}

Option& Parser::positional(const std::string& name, std::string& target, const std::string& help) {
  CLI::Option* option = app_->add_option(
      name,
      [&target](const CLI::results_t& values) {
        target = values.back();
        return true;
      },
      describe(help, target));
  option->type_size(1)->expected(1);
  return remember(
      option, name, [&target](const std::string&, const std::string& v) { target = v; }, name);
}

Option& Parser::positionals(const std::string& name, std::vector<std::string>& target,
                            const std::string& help) {
  CLI::Option* option = app_->add_option(
      name,
      [&target](const CLI::results_t& values) {
        target.assign(values.begin(), values.end());
        return true;
      },
      help);
  option->type_size(1)->expected(-1)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  return remember(
      option, name, [&target](const std::string&, const std::string& v) { target.push_back(v); },
      name + "...");
}

Option& Parser::jobs(int& target, const std::string& help) {
  return add("--jobs", target, help, 1);
}

Option& Parser::out(std::string& target, const std::string& help) {
  return add("--out", target, help, "DIR");
}

Option& Parser::config(std::string& target, const std::string& help) {
  return addValue(
      "--config", help, "FILE", target,
      [&target](const std::string& as, const std::string& v) { target = requireFile(as, v); });
}

Option& Parser::resume(bool& target, const std::string& help) {
  return flag("--resume", target, help);
}

Option& Parser::shard(Shard& target, const std::string& help) {
  return add(
      "--shard",
      [&target](const std::string& v) {
        try {
          target = Shard::parse(v);
        } catch (const std::invalid_argument& e) {
          throw BadValue(std::string("--shard: ") + e.what());
        }
      },
      help, "K/N", "all");
}

Option& Parser::seed(std::uint64_t& target, const std::string& help) {
  return add("--seed", target, help);
}

void Parser::footer(const std::string& text) { app_->footer(text); }

std::optional<int> Parser::parse(int argc, const char* const* argv) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
  return parse(args);
}

std::optional<int> Parser::parse(const std::vector<std::string>& args) {
  // CLI11 takes the arguments reversed (it pops them from the back).
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app_->parse(reversed);
  } catch (const CLI::CallForHelp&) {
    std::cout << help();
    return 0;
  } catch (const CLI::ArgumentMismatch& e) {
    if (const auto unknown = unknownArguments()) return fail(*unknown);
    // CLI11 says "--rounds: 1 required N missing".
    const std::string what = e.what();
    return fail(what.substr(0, what.find(':')) + ": needs a value");
  } catch (const CLI::ParseError& e) {
    if (const auto unknown = unknownArguments()) return fail(*unknown);
    return fail(e.what());
  } catch (const BadValue& e) {
    // An unknown option is reported first: a typo often explains the rest.
    if (const auto unknown = unknownArguments()) return fail(*unknown);
    return fail(e.what());
  }
  return std::nullopt;
}

std::optional<std::string> Parser::unknownArguments() const {
  const std::vector<std::string> rest = app_->remaining();
  if (rest.empty()) return std::nullopt;
  std::string list;
  for (const std::string& a : rest) list += (list.empty() ? "'" : ", '") + a + "'";
  return (rest.size() == 1 ? "unknown option or extra argument "
                           : "unknown options or extra arguments ") +
         list;
}

int Parser::fail(const std::string& message) const {
  std::cerr << tool_ << ": " << message << "\n"
            << "run '" << tool_ << " --help' for the options\n";
  return 2;
}

std::string Parser::help() const { return app_->help(); }

std::optional<std::string> Parser::peek(int argc, const char* const* argv,
                                        const std::string& name) {
  std::optional<std::string> value;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == name && i + 1 < argc)
      value = argv[++i];
    else if (a.rfind(name + "=", 0) == 0)
      value = a.substr(name.size() + 1);
  }
  return value;
}

}  // namespace graspldm_ros::core::cli
