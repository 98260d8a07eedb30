#include "arm_session.hpp"

#include <spdlog/spdlog.h>

#include <iostream>

#include "armlab/common/auth.hpp"

namespace armlab::host::cli {

namespace {

ops::Connection connection(const GlobalOptions& g, const std::string& name, bool command) {
  ops::Connection c;
  c.controller = g.controller;
  c.name = name;
  c.command = command;
  if (!g.token_file.empty()) c.token = auth::read_token_file(g.token_file, "--token-file");
  return c;
}

}  // namespace

ArmConfig load_config(const GlobalOptions& g) {
  spdlog::debug("arm description {}", g.config_path);
  return load_arm_config(g.config_path);
}

namespace {
// The description first, then the token and the connection: a broken --config is named
// before anything else.
ops::ArmSession open(const GlobalOptions& g, const std::string& name, bool command) {
  ArmConfig config = load_config(g);
  return ops::ArmSession(std::move(config), connection(g, name, command));
}
}  // namespace

ArmSession::ArmSession(const GlobalOptions& g, const std::string& client_name, bool command)
    : session(open(g, client_name, command)), config(session.config()), client(session.client()) {}

int print_move(const ops::MoveResult& r, bool as_json) {
  if (as_json)
    std::cout << ops::to_json(r).dump() << "\n";
  else
    std::cout << ops::to_text(r) << "\n";
  return r.succeeded ? 0 : 3;
}

}  // namespace armlab::host::cli
