#include "armlab/hil/camera_server.hpp"

#include <malloc.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <map>
#include <optional>
#include <thread>

#include "armlab/common/error.hpp"
#include "armlab/common/framing.hpp"
#include "armlab/hil/recorder.hpp"
#include "armlab/io/framed_server.hpp"
#include "armlab/proto/wire_check.hpp"
#include "camera.pb.h"

namespace armlab::hil {

namespace pb = armlab::camera::v1;

namespace {

io::SessionLimits session_limits(const CameraServerOptions& o) {
  io::SessionLimits l;
  l.max_message = o.max_request;
  l.max_queued = o.max_queued;  // one frame at a time is queued (busy subscribers skip frames)
  l.idle = std::chrono::milliseconds(0);  // subscribers say nothing after subscribing
  l.read_chunk = 1024;
  l.max_sessions = 0;  // counted in Impl::admit, where one not subscribed can make room
  return l;
}

// After sessions close, their buffers go back to the system once things are quiet.
constexpr auto kTrimAfter = std::chrono::milliseconds(200);

}  // namespace

struct CameraServer::Impl {
  ServoBus& bus;
  World& world;
  std::mutex& mutex;
  CameraRenderer renderer;
  CameraServerOptions options;
  // Subscribers when serving; declared before what holds its sessions, destroyed after.
  std::unique_ptr<io::FramedServer> server;
  std::thread render_thread;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> rendered{0}, recorded{0}, skipped{0};
  std::mutex lighting_mutex;
  std::optional<LightingConfig> pending_lighting;
  LightingConfig lighting;

  // A subscriber's choice of images, set on the I/O thread and read by the render thread.
  struct Subscriber {
    std::shared_ptr<io::FramedSession> session;  // used on the I/O thread only
    std::atomic<bool> subscribed{false}, busy{false};
    std::atomic<bool> colour{true}, depth{true};
    std::atomic<std::uint64_t> requests{0};  // on request: frames asked for and not sent
  };
  std::mutex request_mutex;  // on request: the render thread waits for a request
  std::condition_variable requested;
  std::mutex sessions_mutex;
  std::map<std::uint64_t, std::shared_ptr<Subscriber>> subscribers;  // by session id
  std::atomic<std::uint64_t> evicted{0}, refused{0};
  std::unique_ptr<asio::steady_timer> trim;  // on the server's I/O thread
  bool trim_pending = false;

  Impl(ServoBus& b, World& w, std::mutex& m, CameraRenderer r, CameraServerOptions o)
      : bus(b),
        world(w),
        mutex(m),
        renderer(std::move(r)),
        options(std::move(o)),
        lighting(renderer.config().lighting) {}

  std::shared_ptr<Subscriber> find(std::uint64_t id) {
    const std::lock_guard lock(sessions_mutex);
    const auto it = subscribers.find(id);
    return it == subscribers.end() ? nullptr : it->second;
  }

  io::SessionHandlers handlers() {
    io::SessionHandlers h;
    h.on_open = [this](const std::shared_ptr<io::FramedSession>& s) { admit(s); };
    h.on_frame = [this](io::FramedSession& s, std::string_view payload) {
      const auto sub = find(s.id());
      pb::CameraSubscribe m;
      if (!sub || !proto::lengths_fit(*pb::CameraSubscribe::descriptor(), payload) ||
          !m.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
        spdlog::warn("camera: session {}: {} bytes that are no CameraSubscribe: closed", s.id(),
                     payload.size());
        s.close();  // not a camera client
        return;
      }
      sub->colour = m.colour();
      sub->depth = m.depth();
      sub->subscribed = true;
      if (options.on_request) {
        const std::lock_guard lock(request_mutex);
        ++sub->requests;
        requested.notify_one();
      }
      spdlog::debug("camera: session {} subscribed (colour {}, depth {})", s.id(), m.colour(),
                    m.depth());
    };
    h.on_close = [this](io::FramedSession& s, io::CloseReason reason) {
      spdlog::debug("camera: session {} closed: {}", s.id(), io::to_string(reason));
      {
        const std::lock_guard lock(sessions_mutex);
        subscribers.erase(s.id());
      }
      trim_soon();
    };
    h.on_drained = [this](io::FramedSession& s) {
      if (const auto sub = find(s.id())) sub->busy = false;
    };
    return h;
  }

  // A new session takes a place: a free one, or that of the oldest session not subscribed;
  // else it is closed (I/O thread).
  void admit(const std::shared_ptr<io::FramedSession>& s) {
    std::shared_ptr<io::FramedSession> victim;
    {
      const std::lock_guard lock(sessions_mutex);
      if (subscribers.size() >= std::max<std::size_t>(1, options.max_sessions)) {
        const auto it = std::find_if(subscribers.begin(), subscribers.end(),
                                     [](const auto& e) { return !e.second->subscribed; });
        if (it == subscribers.end()) {
          ++refused;
          s->close();
          return;
        }
        victim = it->second->session;
        subscribers.erase(it);
        ++evicted;
      }
      auto sub = std::make_shared<Subscriber>();
      sub->session = s;
      subscribers[s->id()] = std::move(sub);
    }
    if (victim) victim->close();
  }

  void trim_soon() {
    if (trim_pending || !trim) return;
    trim_pending = true;
    trim->expires_after(kTrimAfter);
    trim->async_wait([this](std::error_code ec) {
      trim_pending = false;
      if (!ec) ::malloc_trim(0);
    });
  }

  // Subscribed sessions.
  std::vector<std::shared_ptr<Subscriber>> live() {
    const std::lock_guard lock(sessions_mutex);
    std::vector<std::shared_ptr<Subscriber>> out;
    for (const auto& [id, s] : subscribers) {
      if (s->subscribed) out.push_back(s);
    }
    return out;
  }

  std::shared_ptr<const std::string> encode(const Frame& frame, double stamp, bool colour,
                                            bool depth) {
    pb::CameraFrame m;
    m.set_index(frame.index);
    m.set_stamp_ns(static_cast<std::int64_t>(stamp * 1e9));
    const CameraConfig& c = renderer.config();
    pb::Intrinsics* in = m.mutable_intrinsics();
    in->set_width(static_cast<std::uint32_t>(frame.width));
    in->set_height(static_cast<std::uint32_t>(frame.height));
    in->set_fx(c.intrinsics.fx);
    in->set_fy(c.intrinsics.fy);
    in->set_cx(c.intrinsics.cx);
    in->set_cy(c.intrinsics.cy);
    if (c.intrinsics.distorted()) {
      for (const double d : c.intrinsics.distortion) in->add_distortion(d);
    }
    if (colour) m.set_colour_bgr(frame.bgr.data(), frame.bgr.size());
    if (depth) {
      // Little-endian on the wire; the hosts this runs on are little-endian too.
      std::string bytes(frame.depth_mm.size() * 2, '\0');
      for (std::size_t i = 0; i < frame.depth_mm.size(); ++i) {
        bytes[2 * i] = static_cast<char>(frame.depth_mm[i] & 0xFF);
        bytes[2 * i + 1] = static_cast<char>(frame.depth_mm[i] >> 8);
      }
      m.set_depth_mm(std::move(bytes));
    }
    m.set_depth_scale(0.001);
    auto out = std::make_shared<std::string>();
    append_frame(*out, m.SerializeAsString());
    return out;
  }

  void send(const std::vector<std::shared_ptr<Subscriber>>& to, const Frame& frame, double stamp) {
    std::shared_ptr<const std::string> kinds[4];  // by colour * 2 + depth
    for (const auto& s : to) {
      if (options.on_request) {
        if (s->requests.load() == 0) continue;
        --s->requests;                      // asked for: sent, however busy the session is
      } else if (s->busy.exchange(true)) {  // still sending the previous frame: skip this one
        ++skipped;
        continue;
      }
      const bool colour = s->colour, depth = s->depth;
      auto& data = kinds[(colour ? 2 : 0) + (depth ? 1 : 0)];
      if (!data) data = encode(frame, stamp, colour, depth);
      server->post([s, data] { s->session->send_framed(data); });
    }
  }

  // On request: waits (a while at most, to see `stop`) until a subscriber asks for a frame.
  bool wait_for_request() {
    std::unique_lock lock(request_mutex);
    return requested.wait_for(lock, std::chrono::milliseconds(100), [this] {
      for (const auto& s : live()) {
        if (s->requests.load() > 0) return true;
      }
      return false;
    });
  }

  void run() {
    // The servos' answers come first: a real camera is another device, and the renderer
    // drops frames rather than delay the bus thread (nice 10 for this thread only; Linux
    // applies a nice value to the thread whose id is given).
    if (::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 10) != 0)
      spdlog::debug("camera: the render thread keeps its priority ({})", std::strerror(errno));
    using Clock = std::chrono::steady_clock;
    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / renderer.config().fps));
    auto next = Clock::now();
    Frame frame;
    std::uint64_t index = 0;
    const double pad = world.config().gripper.pad_thickness;
    bool record_failing = false;  // warned once per run of failures
    while (!stop) {
      if (options.on_request) {
        if (!wait_for_request()) continue;
      } else {
        next += period;
        const auto now = Clock::now();
        if (next < now) next = now + period;  // fell behind: drop frames, keep the rate
        std::this_thread::sleep_until(next);
      }
      const auto to = live();
      const bool recording = !options.record_dir.empty();
      if (to.empty() && !recording) continue;
      FrameTruth truth;
      std::vector<Block> blocks;
      kin::JointAngles q{};
      {
        const std::lock_guard lock(mutex);
        blocks = world.blocks();
        q = world.arm_joints();
        truth.finger_offset = world.finger_offset();
        truth.stamp = bus.time();
        if (recording) {
          truth.blocks = world.truth();
          truth.events = world.events();
          truth.tool = world.tool();
          truth.joints = q;
          truth.gripper = world.gripper_angle();
        }
      }
      {
        const std::lock_guard lock(lighting_mutex);
        if (pending_lighting) {
          renderer.set_lighting(*pending_lighting);
          pending_lighting.reset();
        }
      }
      const std::vector<Solid> arm = arm_solids(world.kinematics(), q, truth.finger_offset - pad);
      renderer.render(blocks, arm, index, frame);
      ++rendered;
      if (!to.empty()) send(to, frame, truth.stamp);
      if (recording && index % options.record_every == 0) {
        try {
          record_frame(options.record_dir, renderer.config(), frame, truth);
          ++recorded;
          record_failing = false;
        } catch (const Error& e) {
          ++skipped;  // a full disk loses frames, not the emulator
          if (!record_failing) spdlog::warn("camera: frame {} not recorded: {}", index, e.what());
          record_failing = true;
        }
      }
      ++index;
    }
  }
};

CameraServer::CameraServer(ServoBus& bus, World& world, std::mutex& mutex, CameraRenderer renderer,
                           CameraServerOptions options)
    : impl_(std::make_unique<Impl>(bus, world, mutex, std::move(renderer), std::move(options))) {
  // The message's descriptor built here, before the server's thread: lengths_fit reads it
  // there, and protobuf builds its descriptor pool lazily on first use.
  (void)pb::CameraSubscribe::descriptor();
  if (!impl_->options.record_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(impl_->options.record_dir, ec);
    if (ec || !std::filesystem::is_directory(impl_->options.record_dir))
      throw Error("--record: cannot make the folder " + impl_->options.record_dir.string());
    if (impl_->options.record_every == 0) impl_->options.record_every = 1;
  }
  if (impl_->options.serve) {
    impl_->server = std::make_unique<io::FramedServer>(impl_->options.host, impl_->options.port,
                                                       session_limits(impl_->options),
                                                       impl_->handlers(), "camera on");
    impl_->trim = std::make_unique<asio::steady_timer>(impl_->server->context());
    impl_->server->start();
  }
  impl_->render_thread = std::thread([this] { impl_->run(); });
}

CameraServer::~CameraServer() {
  impl_->stop = true;
  if (impl_->render_thread.joinable()) impl_->render_thread.join();
  if (impl_->server) impl_->server->stop();
  impl_->trim.reset();  // before the server whose context it uses
}

std::uint16_t CameraServer::port() const noexcept {
  return impl_->server ? impl_->server->port() : 0;
}
std::uint64_t CameraServer::frames_rendered() const noexcept {
  return impl_->rendered;
}
std::uint64_t CameraServer::frames_recorded() const noexcept {
  return impl_->recorded;
}
std::uint64_t CameraServer::frames_skipped() const noexcept {
  return impl_->skipped;
}
std::size_t CameraServer::open_sessions() const noexcept {
  return impl_->server ? impl_->server->open_sessions() : 0;
}
std::uint64_t CameraServer::evicted_sessions() const noexcept {
  return impl_->evicted;
}
std::uint64_t CameraServer::refused_sessions() const noexcept {
  return impl_->refused;
}

void CameraServer::set_lighting(double brightness, double colour_temperature) {
  const std::lock_guard lock(impl_->lighting_mutex);
  LightingConfig l = impl_->pending_lighting.value_or(impl_->lighting);
  if (brightness != 0) {
    if (!(brightness >= 0.2 && brightness <= 3.0))
      throw Error("lighting: brightness " + std::to_string(brightness) + " is outside 0.2..3");
    l.brightness = brightness;
  }
  if (colour_temperature != 0) {
    if (!(colour_temperature >= 2500 && colour_temperature <= 10000)) {
      throw Error("lighting: colour temperature " + std::to_string(colour_temperature) +
                  " K is outside 2500..10000 K");
    }
    l.colour_temperature = colour_temperature;
  }
  impl_->lighting = l;
  impl_->pending_lighting = l;
}

}  // namespace armlab::hil
