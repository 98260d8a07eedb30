// Inside Jobs (core.hpp): the job in progress and its bookkeeping (jobs.cpp), and the table
// of commands with their handlers (commands.cpp), each calling an operation of host/ops.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "armlab/host/motion/planner.hpp"
#include "armlab/host/ops/hooks.hpp"
#include "armlab/host/ops/teach.hpp"
#include "armlab/host/task/cell.hpp"
#include "core.hpp"
#include "worker.hpp"

namespace armlab::host::station {

struct Jobs::Impl {
  Impl(const StationOptions& o, ControllerClient& c, EventLog& l, CalibrationStore& cal, Views& v)
      : options(o),
        client(c),
        log(l),
        calibration(cal),
        views(v),
        planner(o.config),
        teach(c, o.config) {}

  // A command: a job (its handler checks the body, then start()s the work and answers at
  // once) or one that answers at once (run on the commands' thread).
  using Handler = json (*)(Impl&, const json&);
  struct Command {
    const char* name;
    bool job;
    Handler handler;
  };
  [[nodiscard]] static const std::vector<Command>& table();  // commands.cpp
  [[nodiscard]] static const Command* find(const std::string& name);

  json command(const std::string& name, const json& body);
  // Starts `job` as the job `name` (throws Busy while one runs): {job, id}.
  json start(const std::string& name, std::function<json()> job);
  void finish(const std::string& name, std::uint64_t id, const std::function<json()>& job);
  [[nodiscard]] std::string outcome(const std::string& name, json& result) const;
  // Hooks of an operation: its progress into the log as `kind`, the operator's stop.
  [[nodiscard]] ops::Hooks hooks(const std::string& kind);
  // Throws Busy while a job runs (teach's commands wait for it).
  void idle_or_busy(const std::string& what) const;

  [[nodiscard]] task::CellOptions cell_options(const vision::Calibration* cal) const;
  // The calibration, or one made now from a frame taken at the look pose.
  std::shared_ptr<const vision::Calibration> calibrated(bool again);

  const StationOptions& options;
  ControllerClient& client;
  EventLog& log;
  CalibrationStore& calibration;
  Views& views;
  JointPlanner planner;  // the limits a jog is checked against before it starts

  mutable std::mutex mutex;  // guards below
  std::string running;       // the job's name; empty: none
  std::uint64_t job_id = 0;
  Clock::time_point started;
  json last = nullptr;
  std::atomic<bool> stop_requested{false};
  // A home job succeeded since the torque last went off by a command (the first-run guide's
  // second step).
  bool homed = false;
  ops::TeachRecorder teach;  // teach mode's recording

  // Last: they stop (joined) before the state above goes.
  ClockWorker jobs_thread{"job"};
  ClockWorker commands_thread{"commands"};
};

}  // namespace armlab::host::station
