#include "armlab/hil/control_server.hpp"

#include <malloc.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <optional>

#include "armlab/common/contests.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/text.hpp"
#include "armlab/hil/contest_scenes.hpp"
#include "armlab/io/framed_server.hpp"
#include "armlab/proto/wire_check.hpp"
#include "hil.pb.h"

namespace armlab::hil {

namespace pb = armlab::hil::v1;

namespace {

void fill_state(const ServoBus& bus, pb::BusState& state) {
  state.set_time(bus.time());
  state.set_baud_rate(bus.options().baud_rate);
  state.set_paced(bus.options().pace);
  for (std::size_t i = 0; i < bus.servos().size(); ++i) {
    const EmulatedServo& s = bus.servos()[i];
    const JointState& j = bus.joint_of(i);
    pb::ServoState* o = state.add_servos();
    o->set_id(s.id());
    o->set_name(s.config().name);
    o->set_joint(s.config().joint);
    o->set_model(std::string(s.model().name));
    o->set_torque_enabled(s.torque_enabled());
    o->set_operating_mode(static_cast<std::uint32_t>(s.operating_mode()));
    o->set_present_position(static_cast<std::int32_t>(s.value(dxl::reg::kPresentPosition)));
    o->set_goal_position(static_cast<std::int32_t>(s.value(dxl::reg::kGoalPosition)));
    o->set_present_velocity(static_cast<std::int32_t>(s.value(dxl::reg::kPresentVelocity)));
    o->set_present_current(static_cast<std::int32_t>(s.value(dxl::reg::kPresentCurrent)));
    o->set_horn_angle(bus.horn_angle(i));
    o->set_joint_position(j.position);
    o->set_joint_velocity(j.velocity);
    o->set_hardware_error(s.hardware_error());
    o->set_moving(s.value(dxl::reg::kMoving) != 0);
    o->set_silent(bus.silent(i));
    o->set_baud_rate(s.baud_rate());
    o->set_temperature(static_cast<std::uint32_t>(s.value(dxl::reg::kPresentTemperature)));
  }
  pb::BusCounters* c = state.mutable_counters();
  c->set_instructions(bus.counters().instructions);
  c->set_status_packets(bus.counters().status_packets);
  c->set_garbage_bytes(bus.parser_stats().garbage_bytes);
  c->set_crc_errors(bus.parser_stats().crc_errors);
  c->set_length_errors(bus.parser_stats().length_errors + bus.parser_stats().stuffing_errors);
  c->set_timeouts(bus.counters().timeouts);
  c->set_dropped_status(bus.counters().dropped_status);
  c->set_corrupted_bytes(bus.counters().corrupted_bytes);
}

void fill_world(const World& world, double time, pb::WorldState& out) {
  out.set_time(time);
  for (const BlockTruth& t : world.truth()) {
    pb::BlockState* b = out.add_blocks();
    b->set_id(t.block.id);
    b->set_shape(std::string(to_string(t.block.shape)));
    b->set_colour(std::string(to_string(t.block.colour)));
    b->set_size(t.block.size);
    const Eigen::Vector3d c = t.block.pose.translation();
    const Eigen::Matrix3d r = t.block.pose.linear();
    b->set_x(c.x());
    b->set_y(c.y());
    b->set_z(c.z());
    b->set_yaw(std::atan2(r(1, 0), r(0, 0)));
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) b->add_rotation(r(i, k));
    }
    b->set_level(t.level);
    b->set_held(t.held);
    b->set_off_board(t.off_board);
    b->set_support(t.support);
  }
  const WorldEvents& e = world.events();
  pb::WorldEvents* pe = out.mutable_events();
  pe->set_grasps(e.grasps);
  pe->set_releases(e.releases);
  pe->set_misses(e.misses);
  pe->set_knocks(e.knocks);
  pe->set_topples(e.topples);
  pe->set_off_board(e.off_board);
  const Eigen::Matrix4d tool = world.tool().matrix();
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 4; ++k) out.add_tool(tool(i, k));
  }
  out.set_finger_offset(world.finger_offset());
  out.set_held(world.held().value_or(-1));
}

void fill_tracking(const SceneTracker* tracker, pb::WorldState& out) {
  if (tracker == nullptr) return;
  out.set_scene_time(tracker->scene_time());
  out.set_last_change_time(tracker->last_change_time());
  if (tracker->tool_seen()) {
    for (int i = 0; i < 3; ++i) {
      out.add_tool_min(tracker->tool_min()[i]);
      out.add_tool_max(tracker->tool_max()[i]);
    }
  }
  if (const auto& o = tracker->origin()) {
    pb::ContestScene* c = out.mutable_contest();
    c->set_contest(std::string(contest::to_string(o->contest)));
    c->set_level(static_cast<std::uint32_t>(o->level));
    c->set_seed(o->seed);
    c->set_blocks(static_cast<std::uint32_t>(o->blocks));
  }
}

// A count of the request as the spec's int, refused above the scene's limit (before the
// conversion could wrap): "load_scene: random.blocks 1000000 is above the limit of 64 ...".
int scene_count(std::uint32_t value, const char* field, int limit, const char* what) {
  if (value > static_cast<std::uint32_t>(limit)) {
    throw Error(std::string("load_scene: random.") + field + " " + std::to_string(value) +
                " is above the limit of " + std::to_string(limit) + " " + what);
  }
  return static_cast<int>(value);
}

// The request as a SceneSpec; generate_scene checks the rest (the sum of the counts, the
// sizes, the shares) and refuses before it places anything.
std::vector<Block> random_scene(const Board& board, const pb::RandomScene& r) {
  constexpr const char* kObjects = "objects (blocks + distractors) in a random scene";
  SceneSpec spec;
  spec.blocks = scene_count(r.blocks(), "blocks", kMaxSceneObjects, kObjects);
  spec.distractors = scene_count(r.distractors(), "distractors", kMaxSceneObjects, kObjects);
  if (r.sizes_size() > 0) spec.sizes.assign(r.sizes().begin(), r.sizes().end());
  if (r.colours_size() > 0) {
    spec.colours.clear();
    for (const std::string& c : r.colours()) {
      const auto colour = colour_from_string(c);
      if (!colour) throw Error("random scene: '" + c + "' is not a colour");
      spec.colours.push_back(*colour);
    }
  }
  // 0 and 1 both mean no stacks (hil.proto).
  spec.max_stack =
      std::max(1, scene_count(r.max_stack(), "max_stack", kMaxSceneStack, "blocks high"));
  if (r.stack_share() > 0) spec.stack_share = r.stack_share();
  if (r.touch_share() > 0) spec.touch_share = r.touch_share();
  return generate_scene(board, spec, r.seed());
}

// The request's contest and level, refused naming the value and the rule; the scene from
// contest_scene (which refuses a count the contest does not take).
ContestOrigin contest_origin(const pb::ContestScene& r) {
  ContestOrigin o;
  o.contest = contest::parse_contest(r.contest());
  const auto levels = static_cast<std::uint32_t>(contest::level_count(o.contest));
  if (r.level() < 1 || r.level() > levels) {
    throw Error("load_scene: contest " + r.contest() + " has no level " +
                std::to_string(r.level()) + " (levels 1.." + std::to_string(levels) + ")");
  }
  o.level = static_cast<int>(r.level());
  o.seed = r.seed();
  if (r.blocks() > static_cast<std::uint32_t>(kMaxSkyBlocks)) {
    throw Error("load_scene: contest.blocks " + std::to_string(r.blocks()) +
                " is above the limit of " + std::to_string(kMaxSkyBlocks) +
                " blocks in a contest scene");
  }
  o.blocks = static_cast<int>(r.blocks());  // contest_scene checks it against the contest
  return o;
}

void load_scene(World& w, SceneTracker* tracker, const pb::LoadScene& l, double time) {
  std::optional<ContestOrigin> origin;
  if (l.scene_case() == pb::LoadScene::kYaml) {
    w.load(parse_scene(l.yaml(), "scene"));
  } else if (l.scene_case() == pb::LoadScene::kRandom) {
    w.load(random_scene(w.board(), l.random()));
  } else if (l.scene_case() == pb::LoadScene::kContest) {
    origin = contest_origin(l.contest());
    w.load(contest_scene(w.board(), origin->contest, origin->level, origin->seed, origin->blocks));
    origin->blocks = static_cast<int>(w.blocks().size());
  } else {
    throw Error("load_scene: give yaml, random or contest");
  }
  if (tracker != nullptr) tracker->loaded(time, origin);
}

FaultSettings fault_settings(const pb::SetFaults& f) {
  FaultSettings s;
  s.seed = f.seed();
  s.drop_status_fraction = f.drop_status_fraction();
  s.corrupt_byte_fraction = f.corrupt_byte_fraction();
  s.corrupt_instruction_fraction = f.corrupt_instruction_fraction();
  s.extra_delay = f.extra_delay_us() * 1e-6;
  s.delay_jitter = f.delay_jitter_us() * 1e-6;
  return s;
}

std::uint8_t checked_id(std::uint32_t id) {
  if (id > dxl::kMaxId) throw Error("servo id " + std::to_string(id) + " is outside 0..252");
  return static_cast<std::uint8_t>(id);
}

}  // namespace

namespace {

// Applies one request under the bus's mutex, filling `resp`; throws Error naming what it
// refuses.
void dispatch(ServoBus& bus, const pb::HilRequest& req, const TwinAccess& twin,
              pb::HilResponse& resp) {
  const auto need_world = [&]() -> World& {
    if (twin.world == nullptr) throw Error("this emulator has no workspace twin");
    return *twin.world;
  };
  switch (req.request_case()) {
    case pb::HilRequest::kSetLighting:
    case pb::HilRequest::kGetState:
      break;
    case pb::HilRequest::kLoadScene: {
      World& w = need_world();
      load_scene(w, twin.tracker, req.load_scene(), bus.time());
      fill_world(w, bus.time(), *resp.mutable_world());
      fill_tracking(twin.tracker, *resp.mutable_world());
      break;
    }
    case pb::HilRequest::kGetWorld:
      fill_world(need_world(), bus.time(), *resp.mutable_world());
      fill_tracking(twin.tracker, *resp.mutable_world());
      break;
    case pb::HilRequest::kBackDrive:
      bus.back_drive(req.back_drive().joint(), req.back_drive().position(),
                     req.back_drive().max_velocity());
      break;
    case pb::HilRequest::kSetFaults:
      bus.set_faults(fault_settings(req.set_faults()));
      break;
    case pb::HilRequest::kInjectHardwareError:
      if (req.inject_hardware_error().bits() > 0xFF) {
        throw Error("hardware-error: bits " + std::to_string(req.inject_hardware_error().bits()) +
                    " do not fit the 8-bit Hardware Error Status");
      }
      bus.inject_hardware_error(checked_id(req.inject_hardware_error().id()),
                                static_cast<std::uint8_t>(req.inject_hardware_error().bits()));
      break;
    case pb::HilRequest::kSetSilent:
      bus.set_silent(checked_id(req.set_silent().id()), req.set_silent().silent());
      break;
    case pb::HilRequest::kClearFaults:
      bus.clear_faults();
      break;
    case pb::HilRequest::REQUEST_NOT_SET:
      throw Error(
          "empty request: set one of get_state, back_drive, set_faults, "
          "inject_hardware_error, set_silent, clear_faults, load_scene, get_world, "
          "set_lighting");
  }
}

}  // namespace

std::string ControlServer::handle(ServoBus& bus, std::mutex& mutex, std::string_view request,
                                  bool& malformed, const TwinAccess& twin) {
  pb::HilRequest req;
  pb::HilResponse resp;
  malformed = false;
  if (!proto::lengths_fit(*pb::HilRequest::descriptor(), request) ||
      !req.ParseFromArray(request.data(), static_cast<int>(request.size()))) {
    malformed = true;
    resp.set_ok(false);
    resp.set_error("malformed request: " + std::to_string(request.size()) +
                   " bytes that do not parse as armlab.hil.v1.HilRequest");
    return resp.SerializeAsString();
  }
  resp.set_sequence(req.sequence());
  try {
    if (req.request_case() == pb::HilRequest::kSetLighting) {
      if (!twin.set_lighting)
        throw Error("set_lighting: this emulator renders no camera (--camera or --record)");
      twin.set_lighting(req.set_lighting().brightness(), req.set_lighting().colour_temperature());
    }
    const std::lock_guard lock(mutex);
    dispatch(bus, req, twin, resp);
    resp.set_ok(true);
    if (!resp.has_world()) fill_state(bus, *resp.mutable_state());
  } catch (const Error& e) {
    resp.set_ok(false);
    resp.set_error(valid_utf8(e.what()));
  }
  return resp.SerializeAsString();
}

namespace {

io::SessionLimits session_limits(const ControlLimits& c) {
  io::SessionLimits l;
  l.max_message = c.max_request;
  l.max_queued = c.max_queued;  // replies a client has not read yet
  // A client that holds the interface open without a word for this long has gone away.
  l.idle = std::chrono::minutes(10);
  l.max_sessions = 0;  // counted here (Impl::admit), where a silent session can make room
  return l;
}

// After sessions close, their buffers go back to the system once things are quiet: glibc
// keeps freed memory in its arenas otherwise (300 sessions' megabytes stayed).
constexpr auto kTrimAfter = std::chrono::milliseconds(200);

}  // namespace

struct ControlServer::Impl {
  ServoBus& bus;
  std::mutex& mutex;
  TwinAccess twin;
  ControlLimits limits;
  std::atomic<std::uint64_t> malformed{0};  // requests that do not parse
  std::atomic<std::uint64_t> evicted{0}, refused{0};
  // The open sessions (I/O thread only): whether each has sent a whole request.
  struct Entry {
    std::weak_ptr<io::FramedSession> session;
    bool talked = false;
  };
  std::map<std::uint64_t, Entry> sessions;
  io::FramedServer server;
  asio::steady_timer trim{server.context()};
  bool trim_pending = false;

  Impl(ServoBus& b, std::mutex& m, TwinAccess t, ControlLimits l, const std::string& host,
       std::uint16_t port)
      : bus(b),
        mutex(m),
        twin(std::move(t)),
        limits(l),
        server(host, port, session_limits(l), handlers(), "control interface on") {}

  // A new session takes a place: a free one, or that of the oldest session that has not
  // sent a whole request; else it is closed.
  void admit(const std::shared_ptr<io::FramedSession>& s) {
    if (sessions.size() >= std::max<std::size_t>(1, limits.max_sessions)) {
      auto victim = std::find_if(sessions.begin(), sessions.end(),
                                 [](const auto& e) { return !e.second.talked; });
      if (victim == sessions.end()) {
        ++refused;
        s->close();
        return;
      }
      if (const auto old = victim->second.session.lock()) old->close();
      sessions.erase(victim);
      ++evicted;
    }
    sessions[s->id()] = Entry{s, false};
  }

  void trim_soon() {
    if (trim_pending) return;
    trim_pending = true;
    trim.expires_after(kTrimAfter);
    trim.async_wait([this](std::error_code ec) {
      trim_pending = false;
      if (!ec) ::malloc_trim(0);
    });
  }

  io::SessionHandlers handlers() {
    io::SessionHandlers h;
    h.on_open = [this](const std::shared_ptr<io::FramedSession>& s) { admit(s); };
    h.on_frame = [this](io::FramedSession& s, std::string_view request) {
      if (const auto e = sessions.find(s.id()); e != sessions.end()) e->second.talked = true;
      bool bad = false;
      s.send(handle(bus, mutex, request, bad, twin));
      if (bad) {
        ++malformed;
        spdlog::debug("control interface: session {}: a request that does not parse ({} bytes)",
                      s.id(), request.size());
      }
    };
    h.on_close = [this](io::FramedSession& s, io::CloseReason reason) {
      sessions.erase(s.id());
      trim_soon();
      // Closed here for a newer session (or refused): counted, and a flood would fill the log.
      const bool peer = reason == io::CloseReason::kPeerClosed ||
                        reason == io::CloseReason::kSocketError ||
                        reason == io::CloseReason::kLocal;
      spdlog::log(peer ? spdlog::level::debug : spdlog::level::warn,
                  "control interface: session {} closed: {}", s.id(), io::to_string(reason));
    };
    return h;
  }
};

ControlServer::ControlServer(ServoBus& bus, std::mutex& mutex, const std::string& host,
                             std::uint16_t port, TwinAccess twin, ControlLimits limits)
    : impl_(std::make_unique<Impl>(bus, mutex, std::move(twin), limits, host, port)) {
  // The message's descriptor built here, before the server's thread: lengths_fit reads it
  // there, and protobuf builds its descriptor pool lazily on first use.
  (void)pb::HilRequest::descriptor();
  impl_->server.start();
}

ControlServer::~ControlServer() {
  impl_->server.stop();
}

std::uint16_t ControlServer::port() const noexcept {
  return impl_->server.port();
}

std::uint64_t ControlServer::malformed_requests() const noexcept {
  // Frames too large or of a bad length closed their session; they count too.
  return impl_->malformed.load() + impl_->server.bad_frames();
}

std::size_t ControlServer::open_sessions() const noexcept {
  return impl_->server.open_sessions();
}

std::uint64_t ControlServer::evicted_sessions() const noexcept {
  return impl_->evicted.load();
}

std::uint64_t ControlServer::refused_sessions() const noexcept {
  return impl_->refused.load();
}

}  // namespace armlab::hil
