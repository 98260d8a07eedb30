// The control station: armlab-host station serves a page (host/station/web) and its API over HTTP
// (cpp-httplib) for a person in the lab, on the lab PC or a laptop on the same network.
//
//   GET  /                         the page and its files (built into the binary)
//   GET  /api/info                 the arm's joints and limits, the addresses, the calibration
//   GET  /api/events               Server-Sent Events: "state" (joints, tool pose, controller
//                                  status, servos, the job) at the stream rate, "log" lines
//   GET  /api/frame/VIEW.jpg       the latest colour, depth (false colour) or birdseye frame
//                                  as JPEG; ?after=N waits for a frame newer than index N
//   GET  /api/overlay              the detected blocks and tags, in each view's pixels
//   GET  /api/pixel?view=&u=&v=    the depth and the world point under a pixel
//   GET  /api/recording.csv        the joint angles of the last minutes (t, joint, ...)
//   POST /api/command/NAME         a command as JSON (emergency-stop, jog, teach-waypoint,
//                                  click, contest, ...): see Station::command_names()
//
// Loopback by default. On another address every request needs the access token: the
// header "Authorization: Bearer TOKEN", or ?token=TOKEN once (the answer sets a cookie).
// Every request's Host must name this station (a loopback name, the listen address, the
// address the client reached, or one of HttpLimits::hosts: 421 otherwise, against DNS
// rebinding); a POST's Origin, when a browser sends one, must be this station's own (403), and
// a command's body must be Content-Type application/json (415): a page on another site
// cannot send one.
//
// What a stranger's connections can take is bounded (HttpLimits; docs/station.md, "Limits"):
// a connection holds no HTTP thread until its whole request has arrived (one thread polls
// them all, each within its header and body deadlines, the oldest closed when there are
// too many); a body over the limit is refused (413) before it is read and before the token
// is looked at; the event streams are counted (503 beyond); and the requests run on lanes of
// their own threads (the page's GETs, the commands, the event streams, and one for the
// emergency stop alone), so that no flood of one kind delays the emergency stop.
//
// Not real-time code: threads for the camera, the detector, the joint recording, the jobs
// (moves, teach and repeat, pick and place, click to grab/drop, contests: one at a time,
// the operations of host/ops), the commands that answer at once, and HTTP. In lockstep
// (armlab-host --lockstep PATH station) only the joint recording, the jobs' and the
// commands' threads (and the caller of run()) wait on the simulated clock; HTTP's threads
// hand them their work and never touch it, so the clock is not held by a thread waiting for
// a request.
#pragma once
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"

namespace armlab::host::station {

// The HTTP layer's bounds; the defaults suit one lab's pages with room to spare.
struct HttpLimits {
  std::size_t max_header = 16U << 10;  // [bytes] request line and headers; 431 above
  std::size_t max_body = 64U << 10;    // [bytes] a request's body (a command's JSON); 413 above
  // A connection's request line and headers must have arrived this long after it was
  // accepted (or its previous answer was sent); an idle keep-alive connection closes then.
  std::chrono::milliseconds header_deadline{5000};
  std::chrono::milliseconds body_deadline{5000};  // the body, after the headers; 408 late
  std::size_t max_waiting = 256;    // connections waiting for their request; the oldest goes
  std::size_t event_streams = 8;    // /api/events at once; 503 beyond
  std::size_t page_threads = 8;     // the page, its frames and queries (GET)
  std::size_t command_threads = 2;  // POST /api/command/NAME (not the emergency stop)
  std::size_t stop_threads = 1;     // POST /api/command/emergency-stop, nothing else
  int max_json_depth = 32;          // nesting of a command's JSON body; 400 deeper
  // Host names (or addresses) the Host header may give beside the loopback names, the
  // listen address and the address the client connected to (a DNS name for the lab PC).
  std::vector<std::string> hosts;
};

struct StationOptions {
  ArmConfig config;
  std::string listen = "127.0.0.1:0";  // HOST:PORT; port 0 picks a free one
  std::string access_token;            // required (non-empty) off loopback
  std::string controller = "127.0.0.1:47600";
  std::string controller_token;       // the controller's token (common/auth.hpp), or empty
  std::string camera;                 // HOST:PORT of the RGB-D stream (armlab-hil --camera)
  std::string hil;                    // armlab-hil's control HOST:PORT, or empty: no twin
  std::filesystem::path calibration;  // YAML; empty: from the tags of the first frame
  std::filesystem::path board;        // board YAML
  std::filesystem::path colours;      // colour model YAML
  std::filesystem::path teach_dir;    // where teach recordings are saved
  double stream_rate = 50;            // [Hz] state events
  HttpLimits http;
};

class Station {
 public:
  // Connects to the controller (taking its command lock) and the camera, and listens.
  // Throws armlab::Error naming what failed: the address, a refused lock, an off-loopback
  // listen address without an access token.
  explicit Station(StationOptions options);
  ~Station();
  Station(const Station&) = delete;
  Station& operator=(const Station&) = delete;

  [[nodiscard]] std::uint16_t port() const noexcept;
  // Serves until stop() (from another thread or a signal handler's thread).
  void run();
  void stop();

  [[nodiscard]] static std::vector<std::string> command_names();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::host::station
