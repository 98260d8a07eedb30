// The emulator's control interface: armlab.hil.v1 requests over TCP (length-delimited
// protobuf), served on its own thread. Every request is answered; a malformed one gets an
// error response and is counted, an oversized frame closes that connection.
//
// What a stranger's connections can take is bounded (ControlLimits): at most max_sessions
// open, each buffering at most one request of max_request bytes (a frame announcing more
// closes its session at once, counted in malformed_requests()) and max_queued bytes of
// replies it has not read. A connection beyond max_sessions closes the oldest session that
// has not sent a whole request yet, or else is closed itself: clients that talk keep their
// place. Memory the closed sessions held goes back to the system (malloc_trim) shortly after.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "armlab/hil/bus.hpp"
#include "armlab/hil/scene_tracker.hpp"
#include "armlab/hil/world.hpp"

namespace armlab::hil {

// The workspace twin as the control interface reaches it; both parts optional. `world` is
// guarded by the same mutex as the bus.
struct TwinAccess {
  World* world = nullptr;
  // When set (tracking `world`, attached to the bus in its place): told of every scene the
  // interface loads, and its times, extremes and contest go into WorldState.
  SceneTracker* tracker = nullptr;
  // Applies a lighting change (0 keeps a field); throws armlab::Error naming a value out of
  // range. Called without the mutex held.
  std::function<void(double brightness, double colour_temperature)> set_lighting;
};

struct ControlLimits {
  std::size_t max_sessions = 16;         // open at once
  std::size_t max_request = 256U << 10;  // [bytes] one request (a scene's YAML is a few KiB)
  std::size_t max_queued = 1U << 20;     // [bytes] replies unread; the session closes beyond
};

class ControlServer {
 public:
  // Listens on host:port (port 0 picks a free one). Throws IoError when it cannot bind.
  ControlServer(ServoBus& bus, std::mutex& mutex, const std::string& host, std::uint16_t port,
                TwinAccess twin = {}, ControlLimits limits = {});
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  [[nodiscard]] std::uint16_t port() const noexcept;
  [[nodiscard]] std::uint64_t malformed_requests() const noexcept;
  // Sessions open now; connections closed for a newer one (evicted) or at once (refused).
  [[nodiscard]] std::size_t open_sessions() const noexcept;
  [[nodiscard]] std::uint64_t evicted_sessions() const noexcept;
  [[nodiscard]] std::uint64_t refused_sessions() const noexcept;

  // Handles one serialized HilRequest and returns the serialized HilResponse (also used by
  // tests without a socket).
  [[nodiscard]] static std::string handle(ServoBus& bus, std::mutex& mutex,
                                          std::string_view request, bool& malformed,
                                          const TwinAccess& twin = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::hil
