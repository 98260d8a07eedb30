// The station's jobs and its commands that answer at once: the job in progress, its start
// and its end in the log, and the threads they run on. The commands themselves are a table
// (commands.cpp), each calling an operation of host/ops.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "armlab/common/workspace.hpp"
#include "armlab/host/ops/cell_ops.hpp"
#include "armlab/host/vision/calibration.hpp"
#include "jobs_impl.hpp"
#include "rules.hpp"

namespace armlab::host::station {

namespace {
// A bound of a rule as people read it: 0..60, not 0.000000..60.000000.
std::string bound(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
}  // namespace

double number(const json& body, const std::string& key, double lo, double hi,
              std::optional<double> fallback) {
  if (!body.is_object() || !body.contains(key) || body[key].is_null()) {
    if (fallback) return *fallback;
    throw Error(key + ": missing (a number in " + bound(lo) + ".." + bound(hi) + ")");
  }
  if (!body[key].is_number()) throw Error(key + ": " + body[key].dump() + " is not a number");
  const double v = body[key].get<double>();
  if (!std::isfinite(v)) throw Error(key + ": " + body[key].dump() + " is not a finite number");
  if (v < lo || v > hi)
    throw Error(key + ": " + body[key].dump() + " is outside " + bound(lo) + ".." + bound(hi));
  return v;
}

std::string text(const json& body, const std::string& key, std::optional<std::string> fallback) {
  if (!body.is_object() || !body.contains(key) || body[key].is_null()) {
    if (fallback) return *fallback;
    throw Error(key + ": missing (a string)");
  }
  if (!body[key].is_string()) throw Error(key + ": " + body[key].dump() + " is not a string");
  std::string s = body[key].get<std::string>();
  // Names and words only: a control character (a NUL) would end up in messages further on.
  if (std::any_of(s.begin(), s.end(), [](char c) {
        const auto u = static_cast<unsigned char>(c);
        return u < 0x20 || u == 0x7F;
      }))
    throw Error(key + ": " + quote(s) + " has a control character (give printable text)");
  return s;
}

const Jobs::Impl::Command* Jobs::Impl::find(const std::string& name) {
  for (const Command& c : table())
    if (name == c.name) return &c;
  return nullptr;
}

json Jobs::Impl::command(const std::string& name, const json& body) {
  const Command* c = find(name);
  if (c == nullptr) throw Error("command '" + name + "' is not known");
  if (c->job) return c->handler(*this, body);
  return commands_thread.run([this, c, body] { return c->handler(*this, body); });
}

json Jobs::Impl::start(const std::string& name, std::function<json()> job) {
  const std::lock_guard lock(mutex);
  if (!running.empty())
    throw Busy("busy: " + running + " is running; wait for it to end, or press the emergency stop");
  running = name;
  job_id += 1;
  started = Clock::now();
  stop_requested = false;
  log.add("job", name + ": started", json{{"name", name}, {"id", job_id}});
  jobs_thread.post([this, name, id = job_id, job = std::move(job)] { finish(name, id, job); });
  return json{{"job", name}, {"id", job_id}};
}

void Jobs::Impl::finish(const std::string& name, std::uint64_t id,
                        const std::function<json()>& job) {
  json result{{"name", name}, {"id", id}};
  try {
    result["result"] = job();
    result["ok"] = !result["result"].contains("ok") || result["result"]["ok"].get<bool>();
  } catch (const std::exception& e) {
    result["ok"] = false;
    result["error"] = e.what();
  }
  result["seconds"] = std::chrono::duration<double>(Clock::now() - started).count();
  const std::string line = outcome(name, result);  // before the copy: it marks result
  log.add("job", line, result);
  const std::lock_guard lock(mutex);
  if (name == "home" && result["ok"].get<bool>()) homed = true;
  last = result;
  running.clear();
}

// The log's line for a job that ended: done; stopped (an emergency stop or Stop ended it,
// which is what the person asked for, not a failure); or failed, with the error or the
// motion's reason. Marks `result` "stopped" for the page.
std::string Jobs::Impl::outcome(const std::string& name, json& result) const {
  if (result["ok"].get<bool>()) return name + ": done";
  if (stop_requested) {
    result["stopped"] = true;
    return name + ": stopped";
  }
  std::string why;
  if (result.contains("error")) {
    why = result["error"].get<std::string>();
  } else if (result.contains("result") && result.at("result").is_object()) {
    const json& r = result.at("result");
    if (r.contains("reason") && r.at("reason").is_string()) why = r.at("reason").get<std::string>();
  }
  return name + ": failed" + (why.empty() ? std::string() : " (" + why + ")");
}

ops::Hooks Jobs::Impl::hooks(const std::string& kind) {
  ops::Hooks h;
  h.progress = [this, kind](const std::string& line) { log.add(kind, line); };
  h.cancel = &stop_requested;
  return h;
}

void Jobs::Impl::idle_or_busy(const std::string& what) const {
  if (!running.empty()) throw Busy("busy: " + running + " is running; " + what + " waits for it");
}

task::CellOptions Jobs::Impl::cell_options(const vision::Calibration* cal) const {
  task::CellOptions o = ops::cell_options({options.camera, options.board, options.colours});
  if (cal) o.calibration = *cal;
  return o;
}

std::shared_ptr<const vision::Calibration> Jobs::Impl::calibrated(bool again) {
  auto cal = calibration.get();
  if (cal && !again) return cal;
  auto made = std::make_shared<const vision::Calibration>(
      ops::calibrate_at_look_pose(client, options.config, cell_options(nullptr), hooks("cell")));
  calibration.set(made);
  return made;
}

Jobs::Jobs(const StationOptions& options, ControllerClient& commander, EventLog& log,
           CalibrationStore& calibration, Views& views)
    : impl_(std::make_unique<Impl>(options, commander, log, calibration, views)) {}

Jobs::~Jobs() {
  stop();
}

void Jobs::stop() {
  impl_->stop_requested = true;
  impl_->jobs_thread.stop();
  impl_->commands_thread.stop();
}

json Jobs::command(const std::string& name, const json& body) {
  return impl_->command(name, body);
}

bool Jobs::handles(const std::string& name) const {
  return Impl::find(name) != nullptr;
}

std::vector<std::string> Jobs::names() {
  std::vector<std::string> all;
  for (const Impl::Command& c : Impl::table())
    if (c.job) all.emplace_back(c.name);
  for (const Impl::Command& c : Impl::table())
    if (!c.job) all.emplace_back(c.name);
  return all;
}

json Jobs::status() const {
  const std::lock_guard lock(impl_->mutex);
  json out{{"running", !impl_->running.empty()}, {"name", impl_->running}, {"id", impl_->job_id}};
  if (!impl_->running.empty())
    out["seconds"] = std::chrono::duration<double>(Clock::now() - impl_->started).count();
  out["last"] = impl_->last;
  out["teach_steps"] = impl_->teach.steps().size();
  out["teaching"] = impl_->teach.started();
  out["homed"] = impl_->homed;
  return out;
}

void Jobs::interrupt() {
  impl_->stop_requested = true;
}

json Jobs::run_now(std::function<json()> task) {
  return impl_->commands_thread.run(std::move(task));
}

}  // namespace armlab::host::station
