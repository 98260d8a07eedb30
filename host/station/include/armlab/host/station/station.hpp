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
//
// Not real-time code: threads for the camera, the detector, the joint recording, the jobs
// (moves, teach and repeat, pick and place, click to grab/drop, contests: one at a time,
// the operations of host/ops), the commands that answer at once, and HTTP. In lockstep
// (armlab-host --lockstep PATH station) only the joint recording, the jobs' and the
// commands' threads (and the caller of run()) wait on the simulated clock; HTTP's threads
// hand them their work and never touch it, so the clock is not held by a thread waiting for
// a request.
#pragma once
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "armlab/common/arm_config.hpp"

namespace armlab::host::station {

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
