#include "armlab/hil/camera_server.hpp"

#include <asio.hpp>
#include <atomic>
#include <chrono>
#include <cstring>
#include <optional>
#include <thread>

#include "armlab/common/error.hpp"
#include "armlab/common/framing.hpp"
#include "armlab/hil/recorder.hpp"
#include "camera.pb.h"

namespace armlab::hil {

namespace pb = armlab::camera::v1;

struct CameraServer::Impl {
  ServoBus& bus;
  World& world;
  std::mutex& mutex;
  CameraRenderer renderer;
  CameraServerOptions options;
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor{io};
  std::thread io_thread;
  std::thread render_thread;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> rendered{0}, recorded{0}, skipped{0};
  std::mutex lighting_mutex;
  std::optional<LightingConfig> pending_lighting;
  LightingConfig lighting;

  struct Session : std::enable_shared_from_this<Session> {
    asio::ip::tcp::socket socket;
    std::array<char, 1024> buffer{};
    FrameDecoder decoder{1U << 16};
    std::atomic<bool> subscribed{false}, closed{false}, busy{false};
    bool colour = true, depth = true;
    explicit Session(asio::ip::tcp::socket s) : socket(std::move(s)) {}

    void read() {
      socket.async_read_some(
          asio::buffer(buffer), [self = shared_from_this()](std::error_code ec, std::size_t n) {
            if (ec) {
              self->closed = true;
              return;
            }
            self->decoder.feed(std::span<const char>(self->buffer.data(), n));
            std::string_view frame;
            for (;;) {
              const FrameDecoder::Status s = self->decoder.next(frame);
              if (s == FrameDecoder::Status::kNeedMore) break;
              pb::CameraSubscribe sub;
              if (s != FrameDecoder::Status::kFrame ||
                  !sub.ParseFromArray(frame.data(), static_cast<int>(frame.size()))) {
                self->closed = true;  // not a camera client
                self->socket.close();
                return;
              }
              self->colour = sub.colour();
              self->depth = sub.depth();
              self->subscribed = true;
            }
            self->read();
          });
    }
  };
  std::mutex sessions_mutex;
  std::vector<std::shared_ptr<Session>> sessions;

  Impl(ServoBus& b, World& w, std::mutex& m, CameraRenderer r, CameraServerOptions o)
      : bus(b),
        world(w),
        mutex(m),
        renderer(std::move(r)),
        options(std::move(o)),
        lighting(renderer.config().lighting) {}

  void accept() {
    acceptor.async_accept([this](std::error_code ec, asio::ip::tcp::socket socket) {
      if (ec) return;
      socket.set_option(asio::ip::tcp::no_delay(true));
      auto s = std::make_shared<Session>(std::move(socket));
      {
        const std::lock_guard lock(sessions_mutex);
        sessions.push_back(s);
      }
      s->read();
      accept();
    });
  }

  // Subscribed sessions, dropping closed ones.
  std::vector<std::shared_ptr<Session>> live() {
    const std::lock_guard lock(sessions_mutex);
    std::vector<std::shared_ptr<Session>> out;
    std::erase_if(sessions, [](const auto& s) { return s->closed.load(); });
    for (const auto& s : sessions) {
      if (s->subscribed) out.push_back(s);
    }
    return out;
  }

  std::shared_ptr<std::string> encode(const Frame& frame, double stamp, bool colour, bool depth) {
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

  void send(const std::vector<std::shared_ptr<Session>>& to, const Frame& frame, double stamp) {
    std::shared_ptr<std::string> kinds[4];  // by colour * 2 + depth
    for (const auto& s : to) {
      if (s->busy.exchange(true)) {
        ++skipped;
        continue;
      }
      auto& data = kinds[(s->colour ? 2 : 0) + (s->depth ? 1 : 0)];
      if (!data) data = encode(frame, stamp, s->colour, s->depth);
      asio::post(io, [s, data] {
        asio::async_write(s->socket, asio::buffer(*data),
                          [s, data](std::error_code ec, std::size_t) {
                            if (ec) s->closed = true;
                            s->busy = false;
                          });
      });
    }
  }

  void run() {
    using Clock = std::chrono::steady_clock;
    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / renderer.config().fps));
    auto next = Clock::now();
    Frame frame;
    std::uint64_t index = 0;
    const double pad = world.config().gripper.pad_thickness;
    while (!stop) {
      next += period;
      const auto now = Clock::now();
      if (next < now) next = now + period;  // fell behind: drop frames, keep the rate
      std::this_thread::sleep_until(next);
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
        } catch (const Error&) {
          ++skipped;  // a full disk loses frames, not the emulator
        }
      }
      ++index;
    }
  }
};

CameraServer::CameraServer(ServoBus& bus, World& world, std::mutex& mutex, CameraRenderer renderer,
                           CameraServerOptions options)
    : impl_(std::make_unique<Impl>(bus, world, mutex, std::move(renderer), std::move(options))) {
  if (!impl_->options.record_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(impl_->options.record_dir, ec);
    if (ec || !std::filesystem::is_directory(impl_->options.record_dir))
      throw Error("--record: cannot make the folder " + impl_->options.record_dir.string());
    if (impl_->options.record_every == 0) impl_->options.record_every = 1;
  }
  if (impl_->options.serve) {
    try {
      const asio::ip::tcp::endpoint ep(asio::ip::make_address(impl_->options.host),
                                       impl_->options.port);
      impl_->acceptor.open(ep.protocol());
      impl_->acceptor.set_option(asio::ip::tcp::acceptor::reuse_address(true));
      impl_->acceptor.bind(ep);
      impl_->acceptor.listen();
    } catch (const std::system_error& e) {
      throw IoError("camera on " + impl_->options.host + ":" + std::to_string(impl_->options.port) +
                    ": " + e.what());
    }
    impl_->accept();
  }
  impl_->io_thread = std::thread([this] {
    auto guard = asio::make_work_guard(impl_->io);
    impl_->io.run();
  });
  impl_->render_thread = std::thread([this] { impl_->run(); });
}

CameraServer::~CameraServer() {
  impl_->stop = true;
  if (impl_->render_thread.joinable()) impl_->render_thread.join();
  impl_->io.stop();
  if (impl_->io_thread.joinable()) impl_->io_thread.join();
}

std::uint16_t CameraServer::port() const noexcept {
  return impl_->options.serve ? impl_->acceptor.local_endpoint().port() : 0;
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
