// The station's parts behind its HTTP layer (http.cpp): the event log, the calibration the
// views and the jobs share, the camera views (views.cpp, OpenCV), the jobs (jobs.cpp: moves,
// teach and repeat, calibration, click to grab/drop, contests) and the core that owns the
// controller's clients, the joint recording and the state events (station.cpp).
// No OpenCV or httplib here.
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "armlab/common/error.hpp"
#include "armlab/host/clients/controller_client.hpp"
#include "armlab/host/station/station.hpp"

namespace armlab::host::vision {
struct Calibration;
}

namespace armlab::host::station {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

// A command refused because another job runs (HTTP 409).
class Busy : public Error {
 public:
  using Error::Error;
};

// What happened, numbered, for the page's log: jobs starting and ending, contest steps,
// refusals, the emergency stop.
class EventLog {
 public:
  void add(const std::string& kind, const std::string& text, json extra = json::object());
  // The entries after `seq` (at most `limit`); `seq` moves to the last one returned.
  [[nodiscard]] std::vector<json> since(std::uint64_t& seq, std::size_t limit = 100);
  [[nodiscard]] std::uint64_t last() const;

 private:
  static constexpr std::size_t kKeep = 500;
  mutable std::mutex mutex_;
  std::deque<json> entries_;
  std::uint64_t next_ = 1;
  Clock::time_point start_ = Clock::now();
};

// The camera's calibration, replaced whole when a job calibrates again.
class CalibrationStore {
 public:
  void set(std::shared_ptr<const vision::Calibration> c);
  [[nodiscard]] std::shared_ptr<const vision::Calibration> get() const;

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<const vision::Calibration> calibration_;
};

class Feed;

enum class View { kColour, kDepth, kBirdseye };
[[nodiscard]] std::optional<View> parse_view(std::string_view name) noexcept;

// The camera's frames (a thread on TwinFrameSource, reconnecting when the stream ends), the
// views as JPEG, the detector's blocks and tags a few times a second, and the pixel queries.
class Views {
 public:
  Views(const StationOptions& options, const Feed& feed, EventLog& log,
        CalibrationStore& calibration);
  ~Views();
  Views(const Views&) = delete;
  Views& operator=(const Views&) = delete;

  struct Jpeg {
    std::uint64_t index = 0;
    double stamp = 0;
    double scale = 1;  // the view's full-size pixels per pixel of this image (>= 1)
    std::string bytes;
  };
  // The first frame newer than `after` as JPEG, at most `max_width` pixels wide (0: full
  // size; a page asks for what it shows), waiting up to `wait`; nullopt when none came (or
  // the view needs a calibration there is not yet).
  [[nodiscard]] std::optional<Jpeg> jpeg(View view, std::uint64_t after,
                                         std::chrono::milliseconds wait, int max_width = 0);
  // {u, v, depth_mm, world_mm: [x, y, z]} under pixel (u, v) of `view`; throws armlab::Error
  // naming the pixel when it is outside the image or there is no frame or calibration.
  [[nodiscard]] json pixel(View view, double u, double v);
  // {index, blocks: [...], tags: [...]} of the last detection, in each view's pixels.
  [[nodiscard]] json overlay();
  // {frames, fps, width, height, calibrated, connected}
  [[nodiscard]] json summary();
  // Tries a calibration from the latest frame's tags (without moving the arm); the reason
  // when it fails.
  [[nodiscard]] std::optional<std::string> calibrate_from_latest();
  // Someone watches: the camera stays subscribed for the next few seconds (frames, the
  // overlay and pixel queries count as watching too).
  void watch();
  // Takes the calibration saved in `path` (armlab-host calibrate --out); throws ConfigError.
  void load_calibration(const std::filesystem::path& path);
  void stop();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// The jobs: moves (jog, home, sleep), reboot, teach and repeat, calibrate, pick, place,
// click to grab/drop, contests (the operations of host/ops). One at a time on a thread of
// its own; each start returns at once and the job's end is a "job" log entry with its
// result. The commands that answer at once run on a second thread, one after another. Both
// threads wait on the host clock, so the station runs in lockstep; the HTTP threads that
// hand them their work never do.
class Jobs {
 public:
  Jobs(const StationOptions& options, ControllerClient& commander, EventLog& log,
       CalibrationStore& calibration, Views& views);
  ~Jobs();
  Jobs(const Jobs&) = delete;
  Jobs& operator=(const Jobs&) = delete;

  // Commands that answer at once (teach steps, gripper, torque) and jobs (the rest): the
  // answer, or {job, id} for a job started. Throws Busy when a job runs, armlab::Error for a
  // command or argument that is not right (naming it).
  [[nodiscard]] json command(const std::string& name, const json& body);
  [[nodiscard]] bool handles(const std::string& name) const;
  [[nodiscard]] static std::vector<std::string> names();
  // {name, running, id, started_s, last: {name, ok, result | error}}
  [[nodiscard]] json status() const;
  // The job in progress ends at its next step, not resuming an interrupted move (the
  // emergency stop's part here).
  void interrupt();
  // Runs `task` on the commands' thread and returns its answer (or throws its exception):
  // what another part of the station sends the controller (the emergency stop).
  [[nodiscard]] json run_now(std::function<json()> task);
  void stop();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// The controller's state as the page shows it, and the joint recording: a thread reads
// the observer's stream and keeps the last kKeepSeconds of joint angles.
class Feed {
 public:
  static constexpr double kKeepSeconds = 600;
  Feed(const StationOptions& options, ControllerClient& observer);
  ~Feed();
  Feed(const Feed&) = delete;
  Feed& operator=(const Feed&) = delete;
  // The first state newer than `after` (its stamp_ns; moved on), waiting up to `wait`:
  // {t, sampled_ms, age, joints: [{name, position, velocity, effort, commanded}], tool:
  // {x, y, z [mm], roll, pitch, yaw [deg]}, servos: [...], status: {lifecycle, ...,
  // estop_latched, estop_reason, estop_t, estop_ms: the emergency stop's latch}}; nullopt when
  // none came. t is the controller's clock [s]; sampled_ms the wall time of the reading
  // on this machine's clock [ms since the epoch] (0 before the first state is recorded).
  [[nodiscard]] std::optional<json> next(std::int64_t& after, std::chrono::milliseconds wait);
  // The recording as CSV: t [s], then each joint [rad].
  [[nodiscard]] std::string csv() const;
  // The latest state's joint angles [rad], every joint; empty before the first state.
  [[nodiscard]] std::vector<double> positions() const;
  void stop();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// The board of `board_file` (workspace::load_board) for the page's 3D view: {x_mm: [min,
// max], y_mm, grid_mm, tag_size_mm, tags: [{id, centre_mm: [x, y], yaw_deg}]} (world frame).
// Throws ConfigError as load_board does.
[[nodiscard]] json board_json(const std::filesystem::path& board_file);

// The board the twin has now (GET /api/twin: on an HTTP thread, never the commands' thread
// the emergency stop goes through): {contest, level, seed, blocks, truth}; contest "" when
// the scene is not a contest's (a scene file, a random scene); truth the blocks as they are
// (the 3D view draws them beside the detections): [{id, colour, size_mm, centre_mm,
// yaw_deg}]. Throws armlab::Error without a twin, IoError when it does not answer.
[[nodiscard]] json twin_board(const StationOptions& options);

// This machine's wall clock [ms since the epoch]: the stamps the page compares with its own.
[[nodiscard]] double wall_ms();

// A number from a JSON body: `key` must be there (or `fallback` given) and finite, within
// [lo, hi]; else armlab::Error naming the key, the value and the rule.
[[nodiscard]] double number(const json& body, const std::string& key, double lo, double hi,
                            std::optional<double> fallback = std::nullopt);
[[nodiscard]] std::string text(const json& body, const std::string& key,
                               std::optional<std::string> fallback = std::nullopt);

}  // namespace armlab::host::station
