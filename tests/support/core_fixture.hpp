// A ControlCore in-process against the emulated servos, on a simulated clock.
#pragma once

#include <gtest/gtest.h>

#include <memory>

#include "armlab/controller/bus_master.hpp"
#include "armlab/controller/control_core.hpp"
#include "armlab/hil/bus.hpp"
#include "support/emulated_port.hpp"

namespace armlab::controller {

using Clock = ControlCore::Clock;

class CoreTest : public ::testing::Test {
 protected:
  CoreTest()
      : config_(load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml")),
        hil_(config_, hil::BusOptions{}),
        port_(hil_),
        bus_(port_, config_),
        core_(std::make_unique<ControlCore>(config_, bus_)) {}

  // Simulated time t [s] on the controller's clock (configure() reads the real clock once).
  Clock::time_point at(double t) const {
    return base_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t));
  }
  Clock::time_point base_ = Clock::now() + std::chrono::seconds(1);
  // The emulator's time and physics forward to t [s] (never back): for a loop thread that
  // steps it as it talks to the emulated servos.
  void step_to(double t) {
    if (t <= t_) return;
    t_ = t;
    port_.set_time(t);
    hil_.advance(t);
  }
  // Runs `n` cycles at the loop rate, the emulator's physics in step.
  void run(int n) {
    for (int i = 0; i < n; ++i) {
      t_ += core_->period();
      port_.set_time(t_);
      hil_.advance(t_);
      core_->client_seen(at(t_), true);
      core_->cycle(at(t_));
    }
  }
  // A command as the loop gives it: a trajectory is loaded into an executor the core is not
  // running, and a command that goes on over cycles is run (cycles and physics in step)
  // until its result comes.
  CommandResult send(Command::Kind kind, const Trajectory* t = nullptr) {
    Command c;
    c.kind = kind;
    return send(c, t);
  }
  CommandResult send(const Command& c, const Trajectory* t = nullptr) {
    TrajectoryExecutor* ex = nullptr;
    if (t != nullptr) {
      for (auto& slot : executors_) {
        if (slot.get() != core_->executor()) ex = slot.get();
      }
      ex->load(*t);
    }
    CommandResult r;
    if (core_->command(c, ex, at(t_), r)) return r;
    for (int i = 0; i < 2000 && !core_->pop_result(r); ++i) run(1);
    return r;
  }
  // A trajectory moving the elbow (and waist) from where they are.
  std::unique_ptr<Trajectory> move(double elbow, double waist, double time, std::uint64_t id = 7) {
    auto t = std::make_unique<Trajectory>();
    t->id = id;
    t->joints = config_.arm_joint_count();
    t->active[0] = true;
    t->active[2] = true;
    t->interpolation = Interpolation::kCubic;
    t->size = 1;
    t->points[0].time = time;
    t->points[0].position[0] = waist;
    t->points[0].position[2] = elbow;
    return t;
  }
  double truth(std::size_t joint) const { return hil_.joints()[joint].position; }

  ArmConfig config_;
  hil::ServoBus hil_;
  test::EmulatedPort port_;
  BusMaster bus_;
  std::unique_ptr<ControlCore> core_;
  std::array<std::unique_ptr<TrajectoryExecutor>, 2> executors_{
      std::make_unique<TrajectoryExecutor>(), std::make_unique<TrajectoryExecutor>()};
  double t_ = 0;
};

}  // namespace armlab::controller
