// The control station (armlab-host station, token-protected on loopback) against hostile
// clients, with armlab-hil (camera at 2 fps) and armlab-controller as real processes
// (issue 32, findings 4, 5, 6 and the station's part of 8):
//   - with 100 event streams asked for, 100 slow connections (a header line a second, no
//     token) open and the page's threads busy with 24 frame requests, the emergency stop
//     answers and the arm rests within 200 ms; 8 streams are served, the others refused
//     (503) naming the limit; the slow ones get 408 at 5 s; the memory's peak and after;
//   - a 100 MiB POST without the token, five 20 MiB bodies at once and a chunked one are
//     refused (413, 411) before they are read, growing the station by a few MB at most; a
//     JSON body nested past 32 levels is refused naming the limit;
//   - text/plain, a foreign Origin and Host: evil.example are refused (415, 403, 421) and the
//     torque stays on;
//   - an error quoting a string with a NUL in it keeps every character, escaped.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "functional/flood_support.hpp"
#include "support/controller_fixture.hpp"
#include "support/sanitizers.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr const char* kToken = "correct-horse-battery";

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Whether `s` holds one whole answer with a Content-Length.
bool whole_answer(const std::string& s) {
  const std::size_t head = s.find("\r\n\r\n");
  const std::size_t cl = s.find("Content-Length: ");
  if (head == std::string::npos || cl == std::string::npos || cl > head) return false;
  return s.size() >= head + 4 + std::stoul(s.substr(cl + 16));
}

// A connection to the station: reads up to one whole answer (or `enough` bytes).
class Conn : public FloodConnection {
 public:
  using FloodConnection::FloodConnection;
  std::size_t send(std::string_view b, std::chrono::milliseconds wait = 2000ms) {
    return FloodConnection::send(b, wait);
  }
  std::string read(std::chrono::milliseconds wait, std::size_t enough = SIZE_MAX) {
    receive(wait, [&](const std::string& s) { return s.size() >= enough || whole_answer(s); });
    return received();
  }
};

struct Answer {
  int status = 0;
  std::string body;
  double ms = 0;  // from the first byte sent to the whole answer read
};

Answer parse(const std::string& raw, double ms) {
  Answer a;
  a.ms = ms;
  if (raw.size() >= 12 && raw.starts_with("HTTP/1.1 ")) a.status = std::stoi(raw.substr(9, 3));
  const std::size_t head = raw.find("\r\n\r\n");
  if (head != std::string::npos) a.body = raw.substr(head + 4);
  return a;
}

std::string error_of(const Answer& a) {
  const json j = json::parse(a.body, nullptr, false);
  return j.is_object() && j.contains("error") ? j["error"].get<std::string>() : "(" + a.body + ")";
}

class StationFloodTest : public ControllerTest {
 protected:
  void SetUp() override {
    start({"--camera", "127.0.0.1:0", "--fps", "2", "--log-level", "warn"});
    const auto cam = hil_->process->wait_for_line("armlab-hil: camera ", 10s);
    ASSERT_TRUE(cam) << hil_->process->output();
    { std::ofstream(dir_.path() + "/token") << kToken << "\n"; }
    station_ = std::make_unique<ChildProcess>(
        ARMLAB_HOST_EXE,
        std::vector<std::string>{"--config", std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml",
                                 "--controller", "127.0.0.1:" + std::to_string(port_), "station",
                                 "--listen", "127.0.0.1:0", "--camera", *cam, "--access-token-file",
                                 dir_.path() + "/token"});
    const auto l = station_->wait_for_line("armlab-host station: http://127.0.0.1:", 30s);
    ASSERT_TRUE(l) << station_->output();
    http_ = static_cast<std::uint16_t>(std::stoi(*l));
    // Settled: calibrated from the first frame's tags (its detector's memory taken, and no
    // calibration still running when the test ends it).
    const auto by = Clock::now() + 20s;
    while (Clock::now() < by) {
      const json info = json::parse(request("GET /api/info HTTP/1.1").body, nullptr, false);
      if (info.is_object() && info["views"].value("calibrated", false)) break;
      std::this_thread::sleep_for(200ms);
    }
    // And its memory at its plateau (the views' buffers grown): within 512 kB over 1 s.
    for (long last = -1; Clock::now() < by + 10s;) {
      std::this_thread::sleep_for(1000ms);
      const long now = status_kb(station_->pid(), "VmRSS");
      if (last >= 0 && std::abs(now - last) < 512) break;
      last = now;
    }
  }
  void TearDown() override {
    if (station_) {
      const int status = station_->stop();
      EXPECT_EQ(status, 0) << "the station exited with " << status << ":\n" << station_->output();
    }
    ControllerTest::TearDown();
  }

  // One request on a fresh connection: `head` holds the request line and any headers beyond
  // Host, the token (unless `token` is false), Content-Type (application/json unless one
  // is in `head`) and Content-Length.
  Answer request(const std::string& line, const std::string& body = {}, std::string head = {},
                 bool token = true) {
    std::string r = line + "\r\n";
    if (head.find("Host:") == std::string::npos)
      r += "Host: 127.0.0.1:" + std::to_string(http_) + "\r\n";
    if (token) r += std::string("Authorization: Bearer ") + kToken + "\r\n";
    if (head.find("Content-Type:") == std::string::npos && line.starts_with("POST"))
      r += "Content-Type: application/json\r\n";
    r += head + "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
    Conn c(http_);
    const auto t0 = Clock::now();
    c.send(r);
    const std::string raw = c.read(5s);
    return parse(raw, ms_since(t0));
  }
  Answer command(const std::string& name, const json& body, std::string head = {}) {
    return request("POST /api/command/" + name + " HTTP/1.1", body.dump(), std::move(head));
  }
  // The fastest arm joint [rad/s] over 20 ms of the twin's ground-truth positions (its
  // velocity readings are the physics' instantaneous ones, too noisy for this).
  double fastest_arm_joint() {
    const std::vector<double> a = truth();
    const auto ta = Clock::now();
    std::this_thread::sleep_for(20ms);
    const std::vector<double> b = truth();
    const double dt = std::chrono::duration<double>(Clock::now() - ta).count();
    double m = 0;
    for (std::size_t j = 0; j < config_.arm_joint_count(); ++j)
      m = std::max(m, std::abs(b[j] - a[j]) / dt);
    return m;
  }
  bool all_torque_on() {
    const auto st = hil_control_->state();
    bool on = st.servos_size() > 0;
    for (const auto& s : st.servos()) on = on && s.torque_enabled();
    return on;
  }

  TempDir dir_;
  std::unique_ptr<ChildProcess> station_;
  std::uint16_t http_ = 0;
};

TEST_F(StationFloodTest, EmergencyStopGetsThroughEventStreamsAndSlowConnections) {
  // Given 100 event streams asked for and 100 slow connections sending no token, a header
  // line a second.
  const long rss0 = status_kb(station_->pid(), "VmRSS");
  const long peak0 = status_kb(station_->pid(), "VmHWM");
  std::vector<std::unique_ptr<Conn>> streams, slow;
  for (int i = 0; i < 100; ++i) {
    streams.push_back(std::make_unique<Conn>(http_));
    streams.back()->send("GET /api/events HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer " +
                         std::string(kToken) + "\r\n\r\n");
  }
  int served = 0, refused = 0;
  std::string refusal;
  for (auto& s : streams) {
    const Answer a = parse(s->read(3s, 12), 0);
    if (a.status == 200) ++served;
    if (a.status == 503) {
      ++refused;
      refusal = error_of(parse(s->read(2s), 0));
    }
  }
  EXPECT_EQ(served, 8) << "event streams served of 100";
  EXPECT_EQ(refused, 92) << "event streams refused of 100; the last refusal: " << refusal;
  EXPECT_NE(refusal.find("at most 8 event streams"), std::string::npos) << refusal;
  // When the arm moves (a jog through the flood) and the emergency stop is pressed.
  const Answer jog = command("jog", {{"joints", {2.5, 0.0, 0.0, 0.0, 0.0}}, {"seconds", 5.0}});
  ASSERT_EQ(jog.status, 200) << jog.body;
  const auto moving_by = Clock::now() + 4s;
  double fastest = 0;
  while (fastest < 0.3 && Clock::now() < moving_by) fastest = fastest_arm_joint();
  ASSERT_GE(fastest, 0.3) << "rad/s: the jog did not move the arm";
  const auto slow_start = Clock::now();
  for (int i = 0; i < 100; ++i) {
    slow.push_back(std::make_unique<Conn>(http_));
    slow.back()->send("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n");
  }
  for (auto& s : slow) s->send("X-Slow: 1\r\n");  // still trickling in
  // And the page's threads busy: 24 frame requests each waiting 1 s for a frame to come.
  std::vector<std::unique_ptr<Conn>> frames;
  for (int i = 0; i < 24; ++i) {
    frames.push_back(std::make_unique<Conn>(http_));
    frames.back()->send(
        "GET /api/frame/colour.jpg?after=999999999 HTTP/1.1\r\nHost: "
        "127.0.0.1\r\nAuthorization: Bearer " +
        std::string(kToken) + "\r\n\r\n");
  }
  const double opened_ms = ms_since(slow_start);
  const double moving = fastest_arm_joint();
  const auto t0 = Clock::now();
  const Answer stop = command("emergency-stop", json::object());
  int frames_waiting = 0;
  for (auto& f : frames) frames_waiting += f->quiet() ? 1 : 0;
  double rest_ms = -1;
  while (ms_since(t0) < 2000) {
    if (fastest_arm_joint() < 0.02) {
      rest_ms = ms_since(t0);  // the end of the first 20 ms at rest
      break;
    }
  }
  // Then it is answered and the arm rests within 200 ms, the slow connections still open.
  EXPECT_EQ(stop.status, 200) << stop.body;
  EXPECT_GE(moving, 0.2) << "rad/s of the fastest arm joint at the press (the slow connections "
                         << "took " << opened_ms << " ms to open)";
  std::printf(
      "emergency stop through 8 streams, 92 refused, 100 slow connections and 24 "
      "waiting frame requests: answered in %.1f ms, the arm at rest (< 0.02 rad/s) %.1f ms after "
      "the press\n",
      stop.ms, rest_ms);
  EXPECT_LT(stop.ms, 200.0);
  EXPECT_GE(rest_ms, 0.0) << "the arm did not come to rest within 2 s";
  EXPECT_LT(rest_ms, 200.0);
  int open = 0;
  for (auto& s : slow) open += s->quiet() ? 1 : 0;
  EXPECT_EQ(open, 100) << "slow connections still waiting (none answered yet)";
  EXPECT_GE(frames_waiting, 16) << "frame requests still waiting when the stop was answered";
  int waited = 0;  // the frame requests end (204) as the page's threads get to them
  for (auto& f : frames) waited += parse(f->read(5s), 0).status == 204 ? 1 : 0;
  EXPECT_EQ(waited, 24) << "frame requests answered 204 of 24";
  const Answer page = request("GET / HTTP/1.1");
  EXPECT_EQ(page.status, 200);
  EXPECT_LT(page.ms, 500.0) << "the page during the flood";
  // And the slow ones are turned away at their header deadline (5 s).
  std::this_thread::sleep_until(slow_start + 6s);
  int timed_out = 0;
  for (auto& s : slow) timed_out += parse(s->read(1s), 0).status == 408 ? 1 : 0;
  EXPECT_EQ(timed_out, 100) << "slow connections answered 408";
  // The station's memory: the flood's peak, and after it ended.
  const long peak1 = status_kb(station_->pid(), "VmHWM");
  streams.clear();
  slow.clear();
  std::this_thread::sleep_for(1000ms);
  const long rss1 = status_kb(station_->pid(), "VmRSS");
  std::printf(
      "station under 100 event streams and 100 slow connections: RSS %ld kB before, "
      "%ld kB after; peak %ld -> %ld kB (%+ld)\n",
      rss0, rss1, peak0, peak1, peak1 - peak0);
  if (!kMemoryJudged) return;
  EXPECT_LT(peak1 - peak0, 128 * 1024) << "kB the peak grew";
  EXPECT_LT(std::abs(rss1 - rss0), rss0 / 10) << "kB RSS after, against before";
}

TEST_F(StationFloodTest, LargeBodiesAreRefusedBeforeTheyAreRead) {
  const long rss0 = status_kb(station_->pid(), "VmRSS");
  const long hwm0 = status_kb(station_->pid(), "VmHWM");
  // Given a 100 MiB POST without the token.
  const std::string chunk(1U << 20, '[');
  Conn big(http_);
  const auto t0 = Clock::now();
  big.send(
      "POST /api/command/jog HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json"
      "\r\nContent-Length: 104857600\r\n\r\n");
  std::size_t taken = 0;
  for (int i = 0; i < 100; ++i) {
    const std::size_t n = big.send(chunk, 300ms);
    taken += n;
    if (n < chunk.size()) break;  // refused: the station reads no more
  }
  const Answer a = parse(big.read(3s), ms_since(t0));
  // Then 413 naming the limit, most of it never read.
  EXPECT_EQ(a.status, 413) << a.body;
  EXPECT_NE(error_of(a).find("at most 65536 bytes"), std::string::npos) << error_of(a);
  EXPECT_LT(taken, 16U << 20) << "bytes the station took of the 100 MiB (its socket buffers)";
  // Five 20 MiB bodies at once, and a chunked one.
  std::vector<std::thread> five;
  std::atomic<int> refused{0};
  for (int i = 0; i < 5; ++i)
    five.emplace_back([&] {
      Conn c(http_);
      c.send(
          "POST /api/command/jog HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
          "application/json\r\nContent-Length: 20971520\r\n\r\n");
      for (int k = 0; k < 20 && c.send(chunk, 300ms) == chunk.size(); ++k) {
      }
      if (parse(c.read(3s), 0).status == 413) ++refused;
    });
  for (auto& t : five) t.join();
  EXPECT_EQ(refused.load(), 5);
  const Answer chunked =
      request("POST /api/command/jog HTTP/1.1", {}, "Transfer-Encoding: chunked\r\n");
  EXPECT_EQ(chunked.status, 411) << chunked.body;
  // A body nested 100 000 deep is over the size; 40 deep within it names the depth.
  const std::string nested = "{\"joints\": " + std::string(40, '[') + std::string(40, ']') + "}";
  const Answer d40 = request("POST /api/command/jog HTTP/1.1", nested);
  EXPECT_EQ(d40.status, 400);
  EXPECT_NE(error_of(d40).find("deeper than 32 levels"), std::string::npos) << error_of(d40);
  const Answer d1e5 = request("POST /api/command/jog HTTP/1.1",
                              std::string(100000, '[') + std::string(100000, ']'));
  EXPECT_EQ(d1e5.status, 413) << d1e5.body;
  std::this_thread::sleep_for(300ms);
  const long rss1 = status_kb(station_->pid(), "VmRSS");
  const long hwm1 = status_kb(station_->pid(), "VmHWM");
  std::printf(
      "station under the large bodies: RSS %ld -> %ld kB (%+ld), peak %ld -> %ld kB "
      "(%+ld); of the 100 MiB it took %zu bytes, answered in %.1f ms\n",
      rss0, rss1, rss1 - rss0, hwm0, hwm1, hwm1 - hwm0, taken, a.ms);
  EXPECT_LT(rss1 - rss0, 8 * 1024) << "kB the station grew";
  EXPECT_LT(hwm1 - hwm0, 8 * 1024) << "kB the station's peak grew";
}

TEST_F(StationFloodTest, CrossSiteRequestsAreRefused) {
  // Given the torque on (the station's own request).
  ASSERT_EQ(command("torque", {{"on", true}}).status, 200);
  const auto by = Clock::now() + 3s;
  while (!all_torque_on() && Clock::now() < by) std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(all_torque_on()) << "the torque did not come on";
  const std::string off = json{{"on", false}}.dump();
  // A page on another site: text/plain (a "simple" request), a foreign Origin, or both.
  const Answer plain =
      request("POST /api/command/torque HTTP/1.1", off, "Content-Type: text/plain\r\n");
  const Answer foreign =
      request("POST /api/command/torque HTTP/1.1", off, "Origin: http://evil.example\r\n");
  const Answer both = request("POST /api/command/torque HTTP/1.1", off,
                              "Content-Type: text/plain\r\nOrigin: http://evil.example\r\n");
  EXPECT_EQ(plain.status, 415) << plain.body;
  EXPECT_NE(error_of(plain).find("application/json"), std::string::npos) << error_of(plain);
  EXPECT_EQ(foreign.status, 403) << foreign.body;
  EXPECT_NE(error_of(foreign).find("evil.example"), std::string::npos) << error_of(foreign);
  EXPECT_EQ(both.status, 403) << both.body;
  EXPECT_TRUE(all_torque_on()) << "a refused request turned the torque off";
  // DNS rebinding: a name that is not the station's.
  const Answer evil = request("GET /api/info HTTP/1.1", {}, "Host: evil.example\r\n");
  EXPECT_EQ(evil.status, 421) << evil.body;
  EXPECT_NE(error_of(evil).find("'evil.example'"), std::string::npos) << error_of(evil);
  const Answer evil_port = request("GET /api/info HTTP/1.1", {}, "Host: evil.example:80\r\n");
  EXPECT_EQ(evil_port.status, 421);
  const Answer wildcard = request("GET /api/info HTTP/1.1", {}, "Host: 0.0.0.0\r\n");
  EXPECT_EQ(wildcard.status, 421) << "the address a rebinding page in this machine's browser uses";
  // The station's own page and names still work.
  const Answer local = request("GET /api/info HTTP/1.1", {}, "Host: localhost\r\n");
  EXPECT_EQ(local.status, 200) << local.body;
  const std::string self = "http://127.0.0.1:" + std::to_string(http_);
  const Answer own =
      request("POST /api/command/teach-steps HTTP/1.1", "{}", "Origin: " + self + "\r\n");
  EXPECT_EQ(own.status, 200) << own.body;
  const Answer no_token = request("POST /api/command/torque HTTP/1.1", off, {}, false);
  EXPECT_EQ(no_token.status, 401);
  EXPECT_TRUE(all_torque_on());
}

TEST_F(StationFloodTest, ErrorsQuoteEveryCharacter) {
  // A NUL (and a newline) inside a JSON string: the message keeps all of it, escaped.
  const Answer a = command("gripper", {{"action", std::string("op\0en\nnow", 9)}});
  EXPECT_EQ(a.status, 400);
  const std::string e = error_of(a);
  EXPECT_EQ(e, "action: 'op\\u0000en\\u000anow' has a control character (give printable text)");
  const Answer c = command("contest", {{"name", std::string("pick-n-sort\0; rm", 16)}});
  EXPECT_EQ(c.status, 400);
  EXPECT_NE(error_of(c).find("'pick-n-sort\\u0000; rm'"), std::string::npos) << error_of(c);
  const Answer w =
      request("GET /api/frame/colour.jpg?width=1%002 HTTP/1.1");  // a NUL in a query parameter
  EXPECT_EQ(w.status, 400);
  EXPECT_NE(error_of(w).find("'1\\u00002'"), std::string::npos) << error_of(w);
  const Answer n = command("jog", {{"joints", {0, 0, 0, 0, 0}}, {"seconds", 1e300}});
  EXPECT_EQ(error_of(n), "seconds: 1e+300 is outside 0..60");
}

}  // namespace
}  // namespace armlab::test
