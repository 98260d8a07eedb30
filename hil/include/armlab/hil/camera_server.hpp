// The twin's RGB-D camera as a running device: renders the world (blocks and the arm from
// the emulated joints) at the configured rate on its own thread, streams frames to TCP
// subscribers (armlab.camera.v1, proto/camera.proto) and, with a record folder, writes each
// frame as colour PNG, 16-bit depth PNG and ground-truth JSON (see recorder.hpp).
//
// Frames are rendered only while someone subscribes or a recording runs. A subscriber still
// sending the previous frame skips the next one: slow clients get fewer frames, never a queue.
// On request (lockstep, simulated time) the camera renders only when asked: each
// CameraSubscribe a client sends asks for one frame, rendered from the world as it is then
// and stamped with the simulated time.
//
// What a stranger's connections can take is bounded: at most max_sessions open, each
// buffering at most one small request (max_request bytes; a frame announcing more closes the
// session) and max_queued bytes of frames not yet sent. A connection beyond max_sessions
// closes the oldest session that has not subscribed yet, or else is closed itself. Memory
// the closed sessions held goes back to the system (malloc_trim) shortly after.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>

#include "armlab/hil/bus.hpp"
#include "armlab/hil/camera.hpp"
#include "armlab/hil/world.hpp"

namespace armlab::hil {

struct CameraServerOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;              // 0 picks a free port
  bool serve = true;                   // listen for subscribers
  std::filesystem::path record_dir;    // empty: no recording
  std::uint64_t record_every = 1;      // record every n-th rendered frame
  bool on_request = false;             // one frame per CameraSubscribe, none on a timer
  std::size_t max_sessions = 16;       // subscribers (and connections) open at once
  std::size_t max_request = 4096;      // [bytes] a CameraSubscribe is a few bytes
  std::size_t max_queued = 16U << 20;  // [bytes] frames unsent (3 full RGB-D frames)
};

class CameraServer {
 public:
  // `world` and `bus` are read under `mutex` for each frame. Throws IoError when it cannot
  // listen, armlab::Error when the record folder cannot be made.
  CameraServer(ServoBus& bus, World& world, std::mutex& mutex, CameraRenderer renderer,
               CameraServerOptions options);
  ~CameraServer();
  CameraServer(const CameraServer&) = delete;
  CameraServer& operator=(const CameraServer&) = delete;

  [[nodiscard]] std::uint16_t port() const noexcept;
  [[nodiscard]] std::uint64_t frames_rendered() const noexcept;
  [[nodiscard]] std::uint64_t frames_recorded() const noexcept;
  [[nodiscard]] std::uint64_t frames_skipped() const noexcept;  // not sent to a busy client
  // Sessions open now; connections closed for a newer one (evicted) or at once (refused).
  [[nodiscard]] std::size_t open_sessions() const noexcept;
  [[nodiscard]] std::uint64_t evicted_sessions() const noexcept;
  [[nodiscard]] std::uint64_t refused_sessions() const noexcept;
  // The lighting from the next frame on (0 keeps a field); throws armlab::Error naming a
  // value outside its range.
  void set_lighting(double brightness, double colour_temperature);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::hil
