// Teach and repeat in lockstep, once through armlab-host's command line and once through the
// station's HTTP API (armlab-host station), each on a fresh cell (armlab-hil --lockstep with
// its camera, armlab-controller --lockstep): the same hand-taught poses must give the same
// recording and the same repeat, move for move (where it started, where it went, in how
// long, where it arrived), and the same simulated time for the whole repeat: both front
// ends run one operation (host/ops) on the host clock.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "support/controller_fixture.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;
using json = nlohmann::json;

// One HTTP/1.1 request to 127.0.0.1:`port` (the connection closed after it): the status and
// the body.
std::pair<int, std::string> http(std::uint16_t port, const std::string& method,
                                 const std::string& path, const std::string& body = {}) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error("socket failed");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    throw std::runtime_error("station: cannot connect to port " + std::to_string(port));
  }
  const std::string req = method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" +
                          "Content-Type: application/json\r\nConnection: close\r\n" +
                          "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  for (std::size_t sent = 0; sent < req.size();) {
    const ssize_t n = ::send(fd, req.data() + sent, req.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<std::size_t>(n);
  }
  std::string answer;
  char buf[4096];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;)
    answer.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  const std::size_t head = answer.find("\r\n\r\n");
  if (answer.size() < 12 || head == std::string::npos)
    throw std::runtime_error("station: no HTTP answer to " + path + ": '" + answer + "'");
  return {std::stoi(answer.substr(9, 3)), answer.substr(head + 4)};
}

// What a run taught and repeated, as both front ends report it.
struct Outcome {
  json steps;                 // the recording: [{waypoint: [...]}, {gripper: ...}, ...]
  json repeat;                // ops::to_json(RepeatResult)
  std::vector<double> truth;  // the twin's joints after the repeat [rad]
  std::string log;
};

// Hand-taught poses: waist, shoulder, elbow, wrist_angle [rad]; a close after the second.
const std::vector<std::array<double, 4>> kPoses{{0.4, -0.2, 0.6, 0.8}, {-0.5, 0.1, 0.3, 0.6}};

class TeachRepeatLockstepTest : public ControllerTest {
 protected:
  void SetUp() override {}

  // A fresh cell in lockstep: the emulator with its camera, the controller.
  void start_cell() {
    if (controller_) HilProcess::expect_clean_exit(*controller_, "armlab-controller");
    controller_.reset();
    hil_control_.reset();
    hil_.reset();
    dir_ = std::make_unique<TempDir>();
    clock_ = dir_->path() + "/clock";
    start({"--lockstep", clock_, "--camera", "127.0.0.1:0", "--fps", "2"}, {"--lockstep", clock_});
    const auto c = hil_->process->wait_for_line("armlab-hil: camera ", 10s);
    ASSERT_TRUE(c) << hil_->process->output();
    camera_ = *c;
  }
  std::vector<std::string> host_args(std::vector<std::string> rest) const {
    std::vector<std::string> a{
        "--config",     std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml",
        "--controller", "127.0.0.1:" + std::to_string(port_),
        "--lockstep",   clock_};
    a.insert(a.end(), rest.begin(), rest.end());
    return a;
  }
  // Moves the twin's arm by hand to pose `i` and waits (wall time) until it is there.
  void back_drive_to(std::size_t i) {
    const char* joints[] = {"waist", "shoulder", "elbow", "wrist_angle"};
    for (std::size_t j = 0; j < 4; ++j) hil_control_->back_drive(joints[j], kPoses[i][j], 2.0);
    const auto until = std::chrono::steady_clock::now() + 30s;
    std::vector<double> q;
    while (std::chrono::steady_clock::now() < until) {
      q = truth();
      bool there = true;
      for (std::size_t j = 0; j < 4; ++j) there = there && std::abs(q[j] - kPoses[i][j]) < 1e-9;
      if (there) return;
      std::this_thread::sleep_for(20ms);
    }
    FAIL() << "pose " << i << ": the twin's arm did not get there; at " << json(q).dump();
  }

  Outcome through_cli() {
    Outcome run;
    const std::string file = dir_->path() + "/taught.yaml";
    ChildProcess teach(ARMLAB_HOST_EXE, host_args({"--json", "teach", file}), true);
    EXPECT_TRUE(teach.wait_for_line("teach: torque off", 20s)) << teach.output();
    for (std::size_t i = 0; i < kPoses.size(); ++i) {
      back_drive_to(i);
      EXPECT_TRUE(teach.write_stdin("w\n"));
      EXPECT_TRUE(teach.wait_for_line("teach: waypoint " + std::to_string(i), 20s))
          << teach.output();
      if (i == 1) {
        EXPECT_TRUE(teach.write_stdin("close\n"));
      }
    }
    EXPECT_TRUE(teach.write_stdin("q\n"));
    const auto saved = teach.wait_for_line("{\"recorded\"", 20s);
    EXPECT_TRUE(saved) << teach.output();
    if (saved) run.steps = json::parse("{\"recorded\"" + *saved)["recorded"];
    const auto rc = teach.wait_exit(20s);
    EXPECT_TRUE(rc && *rc == 0) << teach.output();
    ChildProcess repeat(ARMLAB_HOST_EXE, host_args({"--json", "repeat", file}), true);
    const auto r = repeat.wait_for_line("{", 120s);
    EXPECT_TRUE(r) << repeat.output();
    if (r) run.repeat = json::parse("{" + *r);
    EXPECT_EQ(repeat.wait_exit(20s).value_or(-1), 0) << repeat.output();
    run.truth = truth();
    run.log = teach.output() + repeat.output();
    return run;
  }

  Outcome through_station() {
    Outcome run;
    ChildProcess station(ARMLAB_HOST_EXE,
                         host_args({"station", "--listen", "127.0.0.1:0", "--camera", camera_,
                                    "--teach-dir", dir_->path()}),
                         true);
    const auto l = station.wait_for_line("armlab-host station: http://127.0.0.1:", 30s);
    if (!l) {
      ADD_FAILURE() << "the station did not start: " << station.output();
      return run;
    }
    const auto port = static_cast<std::uint16_t>(std::stoi(*l));
    const auto post = [&](const std::string& name, const json& body) {
      const auto [status, text] = http(port, "POST", "/api/command/" + name, body.dump());
      EXPECT_EQ(status, 200) << name << ": " << text;
      return json::parse(text, nullptr, false);
    };
    post("teach-start", json::object());
    for (std::size_t i = 0; i < kPoses.size(); ++i) {
      back_drive_to(i);
      post("teach-waypoint", json::object());
      if (i == 1) post("teach-close", json::object());
    }
    run.steps = post("teach-steps", json::object())["steps"];
    post("teach-save", json{{"name", "taught"}});
    const json started = post("teach-repeat", json{{"cycles", 1}});
    const auto until = std::chrono::steady_clock::now() + 120s;
    while (std::chrono::steady_clock::now() < until) {
      const json job = json::parse(http(port, "GET", "/api/job").second, nullptr, false);
      if (job.is_object() && job["last"].is_object() && job["last"]["id"] == started["id"]) {
        EXPECT_TRUE(job["last"]["ok"].get<bool>()) << job.dump();
        run.repeat = job["last"].value("result", json::object());
        break;
      }
      std::this_thread::sleep_for(50ms);
    }
    run.truth = truth();
    station.stop();
    run.log = station.output();
    return run;
  }

  std::unique_ptr<TempDir> dir_;
  std::string clock_, camera_;
};

std::string numbers(const json& j) {
  return j.is_null() ? std::string("(none)") : j.dump();
}

// The largest difference between two equally long arrays of numbers (inf when they differ
// in length).
double largest_difference(const json& a, const json& b) {
  if (!a.is_array() || !b.is_array() || a.size() != b.size()) return INFINITY;
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    d = std::max(d, std::abs(a[i].get<double>() - b[i].get<double>()));
  return d;
}

TEST_F(TeachRepeatLockstepTest, TheStationAndTheCommandLineTeachAndRepeatTheSameTrajectory) {
  // Given the same poses taught by hand on a fresh cell, once through each front end
  start_cell();
  const Outcome cli = through_cli();
  start_cell();
  const Outcome station = through_station();
  const std::string both =
      "\ncommand line: " + cli.repeat.dump() + "\nstation:      " + station.repeat.dump() + "\n";
  // Then the recordings are the same: the waypoints the controller measured, the gripper event
  ASSERT_EQ(cli.steps.size(), 3U) << numbers(cli.steps) << "\n" << cli.log;
  ASSERT_EQ(station.steps.size(), 3U) << numbers(station.steps) << "\n" << station.log;
  for (std::size_t i = 0; i < cli.steps.size(); ++i) {
    if (cli.steps[i].contains("gripper")) {
      EXPECT_EQ(cli.steps[i], station.steps[i]) << "step " << i;
      continue;
    }
    EXPECT_LT(largest_difference(cli.steps[i]["waypoint"], station.steps[i]["waypoint"]), 1e-6)
        << "waypoint " << i << ": command line " << cli.steps[i]["waypoint"].dump() << ", station "
        << station.steps[i]["waypoint"].dump();
  }
  // And the repeats commanded the same trajectory, move for move
  ASSERT_TRUE(cli.repeat.contains("trajectory")) << both << cli.log;
  ASSERT_TRUE(station.repeat.contains("trajectory")) << both << station.log;
  const json& a = cli.repeat["trajectory"];
  const json& b = station.repeat["trajectory"];
  ASSERT_EQ(a.size(), 2U) << both;
  ASSERT_EQ(b.size(), a.size()) << both;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i]["state"], "SUCCEEDED") << "move " << i << both;
    EXPECT_EQ(b[i]["state"], "SUCCEEDED") << "move " << i << both;
    EXPECT_LT(largest_difference(a[i]["from_rad"], b[i]["from_rad"]), 1e-6)
        << "move " << i << " from: " << a[i]["from_rad"].dump() << " vs "
        << b[i]["from_rad"].dump();
    EXPECT_LT(largest_difference(a[i]["goal_rad"], b[i]["goal_rad"]), 1e-6)
        << "move " << i << " goal: " << a[i]["goal_rad"].dump() << " vs "
        << b[i]["goal_rad"].dump();
    EXPECT_EQ(a[i]["points"], b[i]["points"]) << "move " << i << both;
    EXPECT_NEAR(a[i]["duration_s"].get<double>(), b[i]["duration_s"].get<double>(), 1e-9)
        << "move " << i << both;
    // Where the arm arrived, measured: the same physics at the same simulated times
    EXPECT_LT(largest_difference(a[i]["joints_rad"], b[i]["joints_rad"]), 2e-3)
        << "move " << i << " reached: " << a[i]["joints_rad"].dump() << " vs "
        << b[i]["joints_rad"].dump();
  }
  EXPECT_EQ(cli.repeat["gripper_events"], 1) << both;
  EXPECT_EQ(station.repeat["gripper_events"], 1) << both;
  // And both took the same simulated time: every wait, the gripper's travel too, on the host
  // clock (a wall-clock sleep would let the simulated time run on by an arbitrary amount)
  const double ta = cli.repeat["elapsed_s"].get<double>();
  const double tb = station.repeat["elapsed_s"].get<double>();
  EXPECT_NEAR(ta, tb, 0.05) << "repeat took " << ta << " s (command line) and " << tb
                            << " s (station) of simulated time" << both;
  // And the twin's arm ended in the same place
  EXPECT_LT(largest_difference(json(cli.truth), json(station.truth)), 2e-3)
      << "twin's joints after the repeat: " << json(cli.truth).dump() << " vs "
      << json(station.truth).dump();
}

}  // namespace
}  // namespace armlab::test
