// Pick and place of a cube through straight-line approaches: pick, place.
#include "armlab/host/ops/pick_place.hpp"

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "arm_session.hpp"
#include "registry.hpp"

namespace armlab::host::cli {

namespace {

using json = nlohmann::json;

struct PickPlaceArgs {
  std::vector<double> at;  // [mm] pick: the top-face centre; place: the bottom face's
  double yaw = 0;          // [deg]
  double size = 25;        // [mm]
};

int run_pick_place(const GlobalOptions& g, bool pick, const PickPlaceArgs& a) {
  ArmSession s(g);
  ops::PickPlaceRequest req;
  req.pick = pick;
  req.at = Eigen::Vector3d(a.at[0], a.at[1], a.at[2]) * 1e-3;
  req.yaw = a.yaw * kPi / 180.0;
  req.size = a.size * 1e-3;
  const char* what = pick ? "pick" : "place";
  ops::Hooks hooks;
  if (!g.json)
    hooks.progress = [what](const std::string& line) {
      std::cout << what << ": " << line << std::endl;
    };
  const ops::PickPlaceResult r = ops::pick_place(s.client, s.config, req, hooks);
  if (g.json) std::cout << ops::to_json(r).dump() << "\n";
  return 0;
}

}  // namespace

void register_pick_place_commands(Registry& r) {
  const GlobalOptions& g = r.globals();
  auto pick_args = std::make_shared<PickPlaceArgs>();
  auto* pick =
      r.add("pick", "Pick a cube: open, approach above, descend, close, lift (straight lines)",
            [pick_args, &g] { return run_pick_place(g, true, *pick_args); });
  pick->add_option("top", pick_args->at, "X Y Z: the block's top-face centre, world frame [mm]")
      ->required()
      ->expected(3);
  auto place_args = std::make_shared<PickPlaceArgs>();
  auto* place =
      r.add("place", "Place the held cube: approach above, descend, open, retreat (straight lines)",
            [place_args, &g] { return run_pick_place(g, false, *place_args); });
  place
      ->add_option("surface", place_args->at,
                   "X Y Z: where the block's bottom-face centre goes, world frame [mm] "
                   "(Z: the board 0, or the top of a stack)")
      ->required()
      ->expected(3);
  for (const auto& [sub, a] : {std::pair{pick, pick_args}, std::pair{place, place_args}}) {
    sub->add_option("--yaw", a->yaw, "The block's yaw, world frame [deg]")->capture_default_str();
    sub->add_option("--size", a->size, "Cube edge [mm]")
        ->check(CLI::Range(10.0, 60.0))
        ->capture_default_str();
    r.finite(sub).values({"X", "Y", "Z"}, a->at).value("--yaw", a->yaw).value("--size", a->size);
  }
}

}  // namespace armlab::host::cli
