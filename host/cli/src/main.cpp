// armlab-host: the lab-PC command line. Thin main: the shared options, each group's
// subcommands (commands/registry.hpp lists them), and the exit codes: 0 done, 1 an error,
// 2 the controller refused a command, 3 a move that did not succeed, CLI11's on bad usage.
#include <CLI/CLI.hpp>
#include <iostream>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/error.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/clients/host_clock.hpp"
#include "registry.hpp"

int main(int argc, char** argv) {
  namespace cli = armlab::host::cli;
  CLI::App app{
      "armlab-host: the lab PC's side of the RX200 arm: kinematics and commands to "
      "armlab-controller"};
  app.require_subcommand(1);
  cli::GlobalOptions g;
  g.config_path = armlab::default_config_path().string();
  app.add_option("--config", g.config_path, "Arm description (YAML)")->capture_default_str();
  g.controller_option =
      app.add_option("--controller", g.controller, "armlab-controller address HOST:PORT")
          ->capture_default_str();
  app.add_option("--token-file", g.token_file,
                 "File holding armlab-controller's token (its first line), for a controller that "
                 "requires authentication (one listening off loopback); the token is proved by "
                 "HMAC-SHA256 over the controller's challenge, never sent");
  app.add_flag("--json", g.json, "Print results as JSON");
  cli::add_log_level_option(app, g);
  std::string lockstep;
  app.add_option("--lockstep", lockstep,
                 "Run on the simulated clock armlab-hil --lockstep made at this path: every wait "
                 "and timeout in simulated time, the clock held while the host works "
                 "(evaluation runs; docs/evaluation.md)");

  // The subcommands in the order --help lists them; a new group registers here.
  cli::Registry commands(app, g);
  cli::register_motion_commands(commands);
  cli::register_recovery_commands(commands);
  cli::register_teach_commands(commands);
  cli::register_pick_place_commands(commands);
  cli::register_vision_commands(commands);
  cli::register_colour_command(commands);
  cli::register_intrinsics_command(commands);
  cli::register_world_command(commands);
  cli::register_task_commands(commands);
  cli::register_score_command(commands);
  cli::register_station_command(commands);
  CLI11_PARSE(app, argc, argv);

  cli::start_logging(g.log_level);
  try {
    if (!lockstep.empty()) armlab::host::clock::use_lockstep(lockstep);
    return commands.run();
  } catch (const armlab::host::CommandRejected& e) {
    std::cerr << "armlab-host: the controller refused: " << e.what() << "\n";
    return 2;
  } catch (const armlab::Error& e) {
    std::cerr << "armlab-host: " << e.what() << "\n";
    return 1;
  }
}
