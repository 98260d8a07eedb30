// armlab-host's subcommands. Each group lives in a file of its own and adds its subcommands
// to the command line through one register_* function; main() calls them in the order
// --help lists them, parses, and runs the chosen subcommand's action. The camera commands
// are in their own translation units so that only they see OpenCV.
#pragma once

#include <CLI/CLI.hpp>
#include <deque>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/host/cli/finite_args.hpp"

namespace armlab::host::cli {

// The options given before the subcommand, shared by every subcommand.
struct GlobalOptions {
  std::string config_path;                     // arm description (YAML)
  std::string controller = "127.0.0.1:47600";  // armlab-controller HOST:PORT
  std::string token_file;                      // the controller's token; empty: none
  bool json = false;                           // results as JSON
  std::string log_level = "warn";              // spdlog level of the diagnostics on stderr
  const CLI::Option* controller_option = nullptr;

  // Whether --controller was given (not only defaulted).
  [[nodiscard]] bool controller_given() const {
    return controller_option != nullptr && controller_option->count() > 0;
  }
};

// What a subcommand does once the command line is parsed: returns the process exit code;
// errors throw armlab::Error (exit 1; armlab::host::CommandRejected: exit 2).
using Action = std::function<int()>;

class Registry {
 public:
  Registry(CLI::App& app, const GlobalOptions& globals) : app_(app), globals_(globals) {}

  // Adds subcommand `name`; its options go on the returned app. The action reads the
  // options' variables, so they live in state the action owns (a shared_ptr it captures).
  CLI::App* add(const std::string& name, const std::string& description, Action action) {
    CLI::App* sub = app_.add_subcommand(name, description);
    commands_.push_back({sub, std::move(action), {}});
    return sub;
  }

  // Takes a subcommand its own file added to the app (and bound its options).
  void adopt(CLI::App* sub, Action action) { commands_.push_back({sub, std::move(action), {}}); }

  // The numbers among `sub`'s options (variables its action owns), checked to be finite
  // before the action runs: CLI11 takes "nan" and "inf" for numbers.
  FiniteArgs& finite(const CLI::App* sub) {
    for (Command& c : commands_)
      if (c.sub == sub) return c.finite;
    throw std::logic_error("finite: subcommand not registered");
  }

  [[nodiscard]] const GlobalOptions& globals() const noexcept { return globals_; }
  [[nodiscard]] CLI::App& app() const noexcept { return app_; }

  // Runs the action of the subcommand that was parsed, once its numbers are found finite
  // (throws armlab::Error naming the first that is not); 0 when there is none.
  [[nodiscard]] int run() const {
    for (const Command& c : commands_) {
      if (!c.sub->parsed()) continue;
      c.finite.check(c.sub->get_name(), [this] {
        std::vector<std::string> names;
        for (const JointConfig& j : load_arm_config(globals_.config_path).joints)
          names.push_back(j.name);
        return names;
      });
      return c.action();
    }
    return 0;
  }

 private:
  struct Command {
    CLI::App* sub;
    Action action;
    FiniteArgs finite;
  };
  CLI::App& app_;
  const GlobalOptions& globals_;
  std::deque<Command> commands_;  // a deque: finite() hands out references that must stay valid
};

// Adds --log-level to `app` (into globals.log_level).
void add_log_level_option(CLI::App& app, GlobalOptions& globals);
// Sends spdlog's messages to standard error, from `level` up ("armlab-host: warning: ...").
void start_logging(const std::string& level);

// The subcommands, by concern. A new group: a file with its register function, declared
// here and called from main(). The arm's operations themselves (moves, teach and repeat,
// pick and place, click, contests) are host/ops's, which the station runs too: these files
// parse the command line and print the results.
void register_motion_commands(Registry& r);      // motion.cpp: fk state torque gripper home
                                                 //   sleep move ik
void register_recovery_commands(Registry& r);    // recovery.cpp: estop reset-estop clear-fault
                                                 //   reboot
void register_teach_commands(Registry& r);       // teach.cpp: record plot teach repeat
void register_pick_place_commands(Registry& r);  // pick_place.cpp: pick place
void register_vision_commands(Registry& r);      // vision_commands.cpp: calibrate birdseye detect
void register_colour_command(Registry& r);       // colour.cpp: calibrate-colours
void register_intrinsics_command(Registry& r);   // intrinsics_command.cpp: calibrate-intrinsics
void register_world_command(Registry& r);        // world.cpp: world
void register_task_commands(Registry& r);        // contest.cpp: contest click
void register_score_command(Registry& r);        // score.cpp: score
void register_station_command(Registry& r);      // station.cpp: station

}  // namespace armlab::host::cli
