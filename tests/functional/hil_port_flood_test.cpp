// armlab-hil's control and camera ports against hostile clients (issue 32, finding 7), as a
// real process with its camera serving at 2 fps: 300 control connections each holding a
// 1 MiB partial frame, then 300 each holding the largest partial request the port takes,
// grow it by less than 64 MB, its memory comes back within 10 % once they close, and a
// client that had talked before (and a new one) is served throughout; the same on the camera
// port, where a subscriber still gets its frames.
#include <gtest/gtest.h>

#include <thread>

#include "armlab/common/framing.hpp"
#include "camera.pb.h"
#include "functional/flood_support.hpp"
#include "hil.pb.h"
#include "support/hil_fixture.hpp"
#include "support/sanitizers.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// A connection that reads whole frames (length-delimited, common/framing.hpp).
class Raw : public FloodConnection {
 public:
  using FloodConnection::FloodConnection;
  // The first frame that arrives within `wait`, or nullopt.
  std::optional<std::string> frame(std::chrono::milliseconds wait) {
    std::string out;
    const auto first = [&out](const std::string& s) {
      FrameDecoder d(64U << 20);
      d.feed(std::string_view(s));
      std::string_view payload;
      if (d.next(payload) != FrameDecoder::Status::kFrame) return false;
      out = payload;
      return true;
    };
    if (!receive(wait, first)) return std::nullopt;
    return out;
  }
};

// A frame's length prefix announcing `length` bytes, and `have` of them.
std::string partial_frame(std::size_t length, std::size_t have) {
  std::string out;
  append_frame_header(out, length);
  return out + std::string(have, 'x');
}

class HilPortFloodTest : public HilTest {
 protected:
  void SetUp() override {
    start({"--camera", "127.0.0.1:0", "--fps", "2", "--log-level", "error"});
    const auto c = hil_->process->wait_for_line("armlab-hil: camera ", 10s);
    ASSERT_TRUE(c) << hil_->process->output();
    camera_port_ = static_cast<std::uint16_t>(std::stoi(c->substr(c->rfind(':') + 1)));
  }
  long rss() { return status_kb(hil_->process->pid(), "VmRSS"); }
  long peak() { return status_kb(hil_->process->pid(), "VmHWM"); }

  // A camera subscriber's first colour frame, or "" when none came within 3 s.
  std::string camera_frame() {
    Raw sub(camera_port_);
    armlab::camera::v1::CameraSubscribe m;
    m.set_colour(true);
    std::string framed;
    append_frame(framed, m.SerializeAsString());
    sub.send(framed, 1000ms);
    const auto f = sub.frame(3000ms);
    return f.value_or("");
  }

  // Floods `port` with `n` connections, each sending `bytes`: the largest RSS seen while
  // they are open [kB]; they close when it returns.
  long flood(std::uint16_t port, int n, const std::string& bytes) {
    std::vector<std::unique_ptr<Raw>> held;
    long most = 0;
    for (int i = 0; i < n; ++i) {
      held.push_back(std::make_unique<Raw>(port));
      held.back()->send(bytes, 100ms);
      if (i % 50 == 49) most = std::max(most, rss());
    }
    std::this_thread::sleep_for(300ms);
    return std::max(most, rss());
  }

  std::uint16_t camera_port_ = 0;
};

TEST_F(HilPortFloodTest, ControlPortBoundsSessionsAndGivesMemoryBack) {
  // Given a client that has talked, and the emulator's memory with its camera serving.
  (void)control_->state();
  ASSERT_FALSE(camera_frame().empty()) << "no camera frame before the flood";
  std::this_thread::sleep_for(500ms);
  const long rss0 = rss(), peak0 = peak();
  // When 300 connections each hold a 1 MiB partial frame, then 300 more each the largest
  // partial request the port takes (just under 256 KiB).
  const auto t0 = Clock::now();
  const long during_1mib = flood(hil_->control_port, 300, partial_frame(1U << 20, 1U << 20));
  const long during_cap = flood(hil_->control_port, 300, partial_frame(262143, 262000));
  const double flood_s = std::chrono::duration<double>(Clock::now() - t0).count();
  // Then the talking client is still served, and a new one too.
  EXPECT_NO_THROW((void)control_->state()) << "the client that had talked lost its session";
  host::HilClient fresh("127.0.0.1", hil_->control_port);
  EXPECT_NO_THROW((void)fresh.state());
  std::this_thread::sleep_for(1000ms);  // the closes seen, the memory trimmed
  const long rss1 = rss(), peak1 = peak();
  std::printf(
      "armlab-hil control port, 300 x 1 MiB partial frames then 300 x 256 KiB (%.1f s): "
      "RSS before %ld kB, during %ld and %ld kB, after %ld kB; peak %ld -> %ld kB (%+ld)\n",
      flood_s, rss0, during_1mib, during_cap, rss1, peak0, peak1, peak1 - peak0);
  if (!kMemoryJudged) return;
  EXPECT_LT(peak1 - peak0, 64 * 1024) << "kB the peak grew";
  EXPECT_LT(std::max(during_1mib, during_cap) - rss0, 64 * 1024) << "kB RSS grew during";
  EXPECT_LT(std::abs(rss1 - rss0), rss0 / 10) << "kB RSS after, against before";
}

TEST_F(HilPortFloodTest, CameraPortBoundsSessionsAndStillServesASubscriber) {
  ASSERT_FALSE(camera_frame().empty()) << "no camera frame before the flood";
  std::this_thread::sleep_for(500ms);
  const long rss0 = rss(), peak0 = peak();
  // When 300 connections each hold a 1 MiB partial frame, and 300 more say nothing.
  const long during_1mib = flood(camera_port_, 300, partial_frame(1U << 20, 1U << 20));
  std::vector<std::unique_ptr<Raw>> silent;
  for (int i = 0; i < 300; ++i) silent.push_back(std::make_unique<Raw>(camera_port_));
  std::this_thread::sleep_for(300ms);
  const long during_silent = rss();
  // Then a subscriber still gets its frames.
  const std::string f = camera_frame();
  EXPECT_FALSE(f.empty()) << "no frame for a subscriber among 300 silent connections";
  armlab::camera::v1::CameraFrame m;
  EXPECT_TRUE(m.ParseFromString(f));
  EXPECT_GT(m.intrinsics().width(), 0U);
  silent.clear();
  std::this_thread::sleep_for(1000ms);
  const long rss1 = rss(), peak1 = peak();
  std::printf(
      "armlab-hil camera port, 300 x 1 MiB partial frames, 300 silent: RSS before %ld "
      "kB, during %ld and %ld kB, after %ld kB; peak %ld -> %ld kB (%+ld)\n",
      rss0, during_1mib, during_silent, rss1, peak0, peak1, peak1 - peak0);
  if (!kMemoryJudged) return;
  EXPECT_LT(peak1 - peak0, 64 * 1024) << "kB the peak grew";
  EXPECT_LT(std::abs(rss1 - rss0), rss0 / 10) << "kB RSS after, against before";
}

}  // namespace
}  // namespace armlab::test
