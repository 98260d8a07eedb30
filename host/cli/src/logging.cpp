// armlab-host's diagnostics: spdlog on standard error, leaving standard output to results.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "registry.hpp"

namespace armlab::host::cli {

void add_log_level_option(CLI::App& app, GlobalOptions& globals) {
  app.add_option("--log-level", globals.log_level,
                 "Diagnostics on standard error from this level up (results go to standard "
                 "output whatever the level)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
}

void start_logging(const std::string& level) {
  auto logger = spdlog::stderr_color_mt("armlab-host");
  logger->set_pattern("%n: %^%l%$: %v");
  logger->set_level(spdlog::level::from_str(level));
  spdlog::set_default_logger(std::move(logger));
}

}  // namespace armlab::host::cli
