// The twin's ground truth from armlab-hil's control interface: world.
#include <spdlog/spdlog.h>

#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "arm_session.hpp"
#include "armlab/common/endpoint.hpp"
#include "armlab/host/clients/hil_client.hpp"
#include "hil.pb.h"
#include "registry.hpp"

namespace armlab::host::cli {

namespace {

using json = nlohmann::json;
namespace hpb = armlab::hil::v1;

void print_world_json(const hpb::WorldState& w) {
  json blocks = json::array();
  for (const auto& b : w.blocks()) {
    blocks.push_back({{"id", b.id()},
                      {"shape", b.shape()},
                      {"colour", b.colour()},
                      {"size_mm", b.size() * 1e3},
                      {"centre_mm", {b.x() * 1e3, b.y() * 1e3, b.z() * 1e3}},
                      {"yaw_deg", deg(b.yaw())},
                      {"level", b.level()},
                      {"held", b.held()},
                      {"off_board", b.off_board()},
                      {"support", b.support()}});
  }
  const auto& e = w.events();
  std::cout << json{{"blocks", blocks},
                    {"held", w.held()},
                    {"events",
                     {{"grasps", e.grasps()},
                      {"releases", e.releases()},
                      {"misses", e.misses()},
                      {"knocks", e.knocks()},
                      {"topples", e.topples()},
                      {"off_board", e.off_board()}}}}
                   .dump()
            << "\n";
}

void print_world_table(const hpb::WorldState& w) {
  std::cout << std::fixed << std::setprecision(1);
  for (const auto& b : w.blocks()) {
    std::cout << "block " << b.id() << " " << b.colour() << " " << b.shape() << " "
              << b.size() * 1e3 << " mm at (" << b.x() * 1e3 << ", " << b.y() * 1e3 << ", "
              << b.z() * 1e3 << ") mm, yaw " << deg(b.yaw()) << " deg, "
              << (b.held()         ? std::string("held")
                  : b.off_board()  ? std::string("off the board")
                  : b.level() == 0 ? std::string("on the board")
                                   : "level " + std::to_string(b.level()) + " on block " +
                                         std::to_string(b.support()))
              << "\n";
  }
  const auto& e = w.events();
  std::cout << "events: " << e.grasps() << " grasps, " << e.releases() << " releases, "
            << e.misses() << " misses, " << e.knocks() << " knocks, " << e.topples() << " topples, "
            << e.off_board() << " off the board\n";
}

}  // namespace

void register_world_command(Registry& r) {
  const GlobalOptions& g = r.globals();
  struct Args {
    std::string hil = "127.0.0.1:47700";
    std::string contest;  // load this contest's starting board first
    int level = 1;
    std::uint64_t seed = 1;
    std::uint32_t blocks = 0;
  };
  auto a = std::make_shared<Args>();
  auto* world = r.add(
      "world",
      "Print the twin's ground truth from armlab-hil: blocks, levels and event counts; with "
      "--contest, first set the board to that contest's seeded start",
      [a, &g] {
        (void)load_config(g);  // as every arm command: a broken --config is refused first
        const Endpoint ep = parse_endpoint(a->hil, "--hil", false);
        spdlog::debug("reading the twin from armlab-hil {}:{}", ep.host, ep.port);
        HilClient h(ep.host, ep.port);
        const hpb::WorldState w =
            a->contest.empty() ? h.world()
                               : h.load_contest_scene(a->contest, a->level, a->seed, a->blocks);
        if (g.json)
          print_world_json(w);
        else
          print_world_table(w);
        return 0;
      });
  world->add_option("--hil", a->hil, "armlab-hil control interface HOST:PORT")
      ->capture_default_str();
  world->add_option("--contest", a->contest,
                    "Load this contest's seeded starting board into the twin first (pick-n-sort, "
                    "pick-n-stack, line-em-up, stack-em-high, to-the-sky); the twin refuses an "
                    "unknown name or level, naming it");
  world->add_option("--level", a->level, "With --contest: the level")->capture_default_str();
  world->add_option("--seed", a->seed, "With --contest: the board's seed")->capture_default_str();
  world->add_option("--blocks", a->blocks, "With --contest to-the-sky: its small cubes (0: 24)")
      ->capture_default_str();
}

}  // namespace armlab::host::cli
