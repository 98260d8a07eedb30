// The station's log, its shared calibration and its feed of the controller's state.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <optional>
#include <sstream>

#include "armlab/common/arm_solids.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/common/workspace.hpp"
#include "controller.pb.h"
#include "core.hpp"

namespace armlab::host::station {

namespace pb = armlab::controller::v1;

double wall_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void EventLog::add(const std::string& kind, const std::string& text, json extra) {
  const std::lock_guard lock(mutex_);
  json e{{"seq", next_++},
         {"t", std::chrono::duration<double>(Clock::now() - start_).count()},
         {"kind", kind},
         {"text", text}};
  if (extra.is_object() && !extra.empty()) e["data"] = std::move(extra);
  entries_.push_back(std::move(e));
  while (entries_.size() > kKeep) entries_.pop_front();
}

std::vector<json> EventLog::since(std::uint64_t& seq, std::size_t limit) {
  const std::lock_guard lock(mutex_);
  std::vector<json> out;
  for (const json& e : entries_) {
    if (e["seq"].get<std::uint64_t>() <= seq) continue;
    out.push_back(e);
    if (out.size() >= limit) break;
  }
  if (!out.empty()) seq = out.back()["seq"].get<std::uint64_t>();
  return out;
}

std::uint64_t EventLog::last() const {
  const std::lock_guard lock(mutex_);
  return next_ - 1;
}

void CalibrationStore::set(std::shared_ptr<const vision::Calibration> c) {
  const std::lock_guard lock(mutex_);
  calibration_ = std::move(c);
}

std::shared_ptr<const vision::Calibration> CalibrationStore::get() const {
  const std::lock_guard lock(mutex_);
  return calibration_;
}

struct Feed::Impl {
  Impl(const StationOptions& o, ControllerClient& c)
      : options(o), observer(c), kinematics(o.config) {}

  const StationOptions& options;
  ControllerClient& observer;
  kin::ArmKinematics kinematics;

  struct Sample {
    std::int64_t stamp = 0;
    std::vector<double> q;
  };
  mutable std::mutex mutex;  // guards below
  std::deque<Sample> samples;
  // The controller's clock read against this machine's wall clock: for each state, the
  // wall time it reached the recorder minus its stamp. The least over the last kOffsetKeep
  // states is the offset with the least delay in it (the arrival of a state can only be
  // late), so stamp + offset is the wall time of the reading, late by at most the
  // fastest transport seen.
  static constexpr std::size_t kOffsetKeep = 250;
  std::deque<double> offsets_ms;
  double offset_ms = 0;
  std::vector<std::string> names;
  // The latest state and status as they came: what the page's events and the views read,
  // without waiting on the host clock themselves (in lockstep only this thread does).
  pb::JointState latest;
  pb::ControllerStatus latest_status;
  std::condition_variable arrived;
  std::atomic<bool> stopping{false};
  std::thread thread;

  void record() {
    while (!stopping) {
      try {
        const pb::JointState s = observer.next_state(std::chrono::milliseconds(200));
        const pb::ControllerStatus st = observer.status();
        const double arrived_ms = wall_ms();
        Sample x{s.stamp_ns(), {}};
        for (const auto& j : s.joints()) x.q.push_back(j.position());
        const std::lock_guard lock(mutex);
        latest = s;
        latest_status = st;
        arrived.notify_all();
        if (names.empty())
          for (const auto& j : s.joints()) names.push_back(j.name());
        if (!samples.empty() && samples.back().stamp == x.stamp) continue;
        offsets_ms.push_back(arrived_ms - static_cast<double>(x.stamp) * 1e-6);
        while (offsets_ms.size() > kOffsetKeep) offsets_ms.pop_front();
        offset_ms = *std::min_element(offsets_ms.begin(), offsets_ms.end());
        samples.push_back(std::move(x));
        while (samples.size() > 1 &&
               static_cast<double>(samples.back().stamp - samples.front().stamp) * 1e-9 >
                   kKeepSeconds)
          samples.pop_front();
      } catch (const std::exception&) {
        // no state within the wait (the controller restarting): try again
      }
    }
  }

  json state_json(const pb::JointState& s, const pb::ControllerStatus& st) {
    json joints = json::array();
    kin::JointAngles q{};
    for (int i = 0; i < s.joints_size(); ++i) {
      const auto& j = s.joints(i);
      joints.push_back(json{{"name", j.name()},
                            {"position", j.position()},
                            {"velocity", j.velocity()},
                            {"effort", j.effort()},
                            {"commanded", j.commanded_position()}});
      if (static_cast<std::size_t>(i) < q.size()) q[static_cast<std::size_t>(i)] = j.position();
    }
    const Eigen::Isometry3d tool = kinematics.fk_world(q);
    json solids = solids_json(q, s);
    const kin::RollPitchYaw rpy = kin::to_rpy(tool.rotation());
    const auto deg = [](double r) { return std::round(r * 1800 / kPi) / 10; };
    json servos = json::array();
    for (const auto& h : s.servos()) {
      const ServoConfig* c = options.config.servo(static_cast<std::uint8_t>(h.id()));
      servos.push_back(json{{"id", h.id()},
                            {"name", c != nullptr ? c->name : std::string()},
                            {"temperature", h.temperature()},
                            {"voltage", h.voltage()},
                            {"error", h.hardware_error()},
                            {"error_text", h.hardware_error_text()},
                            {"responding", h.responding()}});
    }
    const auto r1 = [](double v) { return std::round(v * 10) / 10; };
    double sampled_ms = 0;
    std::optional<double> offset;  // [ms] none before the first state is recorded
    {
      const std::lock_guard lock(mutex);
      if (!offsets_ms.empty()) {
        offset = offset_ms;
        sampled_ms = static_cast<double>(s.stamp_ns()) * 1e-6 + offset_ms;
      }
    }
    return json{{"t", static_cast<double>(s.stamp_ns()) * 1e-9},
                {"sampled_ms", sampled_ms},
                {"age", s.age()},
                {"joints", std::move(joints)},
                {"tool",
                 {{"x", r1(tool.translation().x() * 1e3)},
                  {"y", r1(tool.translation().y() * 1e3)},
                  {"z", r1(tool.translation().z() * 1e3)},
                  {"roll", deg(rpy.roll)},
                  {"pitch", deg(rpy.pitch)},
                  {"yaw", deg(rpy.yaw)}}},
                {"servos", std::move(servos)},
                {"solids", std::move(solids)},
                {"status", status_json(st, offset)}};
  }

  // The arm's link solids at `q` (common/arm_solids.hpp), for the page's 3D view: each
  // {part, half_mm: [3], m: world_from_solid's first three rows, row-major, translation [mm]}.
  json solids_json(const kin::JointAngles& q, const pb::JointState& s) const {
    const int g = options.config.joint_index(options.config.gripper.joint);
    const double angle = g >= 0 && g < s.joints_size() ? s.joints(g).position() : 0.0;
    const double fingers =
        options.config.finger_offset(angle) - options.config.gripper.pad_thickness;
    const auto r4 = [](double v) { return std::round(v * 1e4) / 1e4; };
    json out = json::array();
    for (const kin::Solid& x : kin::arm_solids(kinematics, q, fingers)) {
      json m = json::array();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) m.push_back(r4(x.pose.linear()(r, c)));
        m.push_back(std::round(x.pose.translation()(r) * 1e4) / 10);
      }
      const Eigen::Vector3d h = x.half_extents * 1e3;
      out.push_back(json{
          {"part", static_cast<int>(x.part)},
          {"half_mm",
           {std::round(h.x() * 10) / 10, std::round(h.y() * 10) / 10, std::round(h.z() * 10) / 10}},
          {"m", std::move(m)}});
    }
    return out;
  }

  // The controller's status; `offset_ms` moves its clock onto this machine's wall clock. The latch
  // (estop_*): whether an emergency stop holds the arm until a reset, who sent it, and when:
  // estop_t on the controller's clock [s] (as t), estop_ms this machine's wall time of it [ms since
  // the epoch] (0 when not latched or not known).
  static json status_json(const pb::ControllerStatus& st, std::optional<double> offset_ms) {
    const auto& loop = st.loop();
    const double estop_t = static_cast<double>(st.estop_stamp_ns()) * 1e-9;
    const bool when = st.estop_latched() && st.estop_stamp_ns() != 0 && offset_ms;
    return json{{"lifecycle", pb::ControllerStatus::Lifecycle_Name(st.lifecycle())},
                {"fault", st.fault_reason()},
                {"moving", st.moving()},
                {"command_client", st.command_client()},
                {"estop_latched", st.estop_latched()},
                {"estop_reason", st.estop_reason()},
                {"estop_t", estop_t},
                {"estop_ms", when ? estop_t * 1e3 + *offset_ms : 0.0},
                {"rate", loop.rate()},
                {"measured_rate", loop.period_mean() > 0 ? 1.0 / loop.period_mean() : 0.0},
                {"cycles", loop.cycles()},
                {"overruns", loop.overruns()},
                {"jitter_p99_us", loop.jitter_p99() * 1e6},
                {"read_timeouts", loop.read_timeouts()},
                {"crc_errors", loop.crc_errors()}};
  }
};

Feed::Feed(const StationOptions& options, ControllerClient& observer)
    : impl_(std::make_unique<Impl>(options, observer)) {
  impl_->thread = std::thread([this] { impl_->record(); });
}

Feed::~Feed() {
  stop();
}

void Feed::stop() {
  if (impl_->stopping.exchange(true)) return;
  {
    const std::lock_guard lock(impl_->mutex);
    impl_->arrived.notify_all();
  }
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::optional<json> Feed::next(std::int64_t& after, std::chrono::milliseconds wait) {
  pb::JointState s;
  pb::ControllerStatus st;
  {
    std::unique_lock lock(impl_->mutex);
    if (!impl_->arrived.wait_for(
            lock, wait, [&] { return impl_->stopping || impl_->latest.stamp_ns() > after; }) ||
        impl_->stopping)
      return std::nullopt;
    s = impl_->latest;
    st = impl_->latest_status;
  }
  after = s.stamp_ns();
  return impl_->state_json(s, st);
}

std::vector<double> Feed::positions() const {
  const std::lock_guard lock(impl_->mutex);
  std::vector<double> q;
  for (const auto& j : impl_->latest.joints()) q.push_back(j.position());
  return q;
}

std::string Feed::csv() const {
  const std::lock_guard lock(impl_->mutex);
  std::ostringstream out;
  out << "t";
  for (const std::string& n : impl_->names) out << "," << n;
  out << "\n";
  if (impl_->samples.empty()) return out.str();
  const std::int64_t t0 = impl_->samples.front().stamp;
  for (const auto& s : impl_->samples) {
    out << std::fixed << std::setprecision(4) << static_cast<double>(s.stamp - t0) * 1e-9;
    out << std::setprecision(6);
    for (const double v : s.q) out << "," << v;
    out << "\n";
  }
  return out.str();
}

json board_json(const std::filesystem::path& board_file) {
  const workspace::Board b = workspace::load_board(board_file);
  const auto mm = [](double v) { return std::round(v * 1e4) / 10; };
  json tags = json::array();
  for (const workspace::BoardTag& t : b.tags)
    tags.push_back(json{{"id", t.id},
                        {"centre_mm", {mm(t.centre.x()), mm(t.centre.y())}},
                        {"yaw_deg", std::round(t.yaw * 1800 / kPi) / 10}});
  return json{{"x_mm", {mm(b.x_min), mm(b.x_max)}},
              {"y_mm", {mm(b.y_min), mm(b.y_max)}},
              {"grid_mm", mm(b.grid)},
              {"tag_size_mm", mm(b.tag_size)},
              {"tags", std::move(tags)}};
}

}  // namespace armlab::host::station
