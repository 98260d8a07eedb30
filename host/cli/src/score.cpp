// A contest's score from the twin's ground truth: score NAME --level L --hil HOST:PORT.
#include "armlab/host/score/score.hpp"

#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>

#include "armlab/common/endpoint.hpp"
#include "armlab/host/clients/hil_client.hpp"
#include "hil.pb.h"
#include "registry.hpp"

namespace armlab::host::cli {

namespace {

struct ScoreArgs {
  std::string contest;
  int level = 1;
  std::string hil = "127.0.0.1:47700";
  double time = 0;  // [s] with --time
  const CLI::Option* time_option = nullptr;
  bool json = false;
};

int run_score(const ScoreArgs& a, const GlobalOptions& g) {
  const contest::Contest c = contest::parse_contest(a.contest);
  contest::check_level(c, a.level);
  const Endpoint ep = parse_endpoint(a.hil, "--hil", false);
  spdlog::debug("scoring {} level {} from armlab-hil {}:{}", a.contest, a.level, ep.host, ep.port);
  HilClient h(ep.host, ep.port);
  const std::optional<double> elapsed =
      a.time_option->count() > 0 ? std::optional<double>(a.time) : std::nullopt;
  const task::ScoreReport r = task::score(c, a.level, h.world(), elapsed);
  if (a.json || g.json)
    std::cout << task::to_json(r) << "\n";
  else
    std::cout << task::to_text(r);
  return 0;
}

}  // namespace

void register_score_command(Registry& r) {
  const GlobalOptions& g = r.globals();
  auto a = std::make_shared<ScoreArgs>();
  auto* sub = r.add("score",
                    "Score a contest from the twin's ground truth (armlab-hil): the points rule by "
                    "rule, the time and the on-time bonus (docs/contests.md)",
                    [a, &g] { return run_score(*a, g); });
  sub->add_option("NAME", a->contest, "The contest: " + contest::contest_names())->required();
  sub->add_option("--level", a->level, "The level (1..3; to-the-sky: 1)")->capture_default_str();
  sub->add_option("--hil", a->hil, "armlab-hil control interface HOST:PORT")->capture_default_str();
  a->time_option = sub->add_option(
      "--time", a->time,
      "The time the run took [s] (default: the twin's, from the scene's load to the last grasp, "
      "release, knock or topple)");
  sub->add_flag("--json", a->json, "Print the report as JSON (as the global --json)");
  r.finite(sub).value("--time", a->time);
}

}  // namespace armlab::host::cli
