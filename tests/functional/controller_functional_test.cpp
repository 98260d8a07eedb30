// armlab-controller driving armlab-hil, both as processes; a C++ client on loopback TCP.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <thread>

#include "armlab/controller/bus_master.hpp"
#include "armlab/controller/trajectory.hpp"
#include "support/controller_fixture.hpp"

namespace armlab::test {
namespace {

using namespace std::chrono_literals;
using host::CommandRejected;
using host::JointTrajectory;
using host::TrajectoryPoint;
namespace pb = armlab::controller::v1;

// The tolerance we state for ground truth following a trajectory: 0.03 rad, which covers
// the servo's tracking lag and a few milliseconds of clock offset at up to 1 rad/s.
constexpr double kFollowTolerance = 0.03;

JointTrajectory three_joint_move(const std::vector<double>& q0) {
  JointTrajectory t;
  t.joint_names = {"waist", "shoulder", "elbow"};
  t.points.push_back({1.0, {q0[0] + 0.4, -0.6, 0.9}, {}, {}});
  t.points.push_back({2.0, {q0[0] + 0.8, -0.3, 0.5}, {}, {}});
  return t;
}

TEST_F(ControllerTest, GroundTruthFollowsATrajectoryAndEndsAtTheGoal) {
  auto client = connect();
  client->set_torque(true);
  std::this_thread::sleep_for(50ms);
  const std::vector<double> q0 = truth();
  const JointTrajectory t = three_joint_move(q0);
  // The same trajectory, sampled here from the same start (at rest where the arm is).
  auto planned = std::make_unique<controller::Trajectory>();
  planned->joints = config_.arm_joint_count();
  planned->interpolation = controller::Interpolation::kCubic;
  planned->size = t.points.size();
  const std::array<std::size_t, 3> idx{0, 1, 2};
  for (std::size_t k = 0; k < t.points.size(); ++k) {
    planned->points[k].time = t.points[k].time_from_start;
    for (std::size_t i = 0; i < 3; ++i) {
      planned->active[idx[i]] = true;
      planned->points[k].position[idx[i]] = t.points[k].positions[i];
    }
  }
  controller::Setpoint start;
  for (std::size_t j = 0; j < config_.arm_joint_count(); ++j) start.position[j] = q0[j];
  auto ex = std::make_unique<controller::TrajectoryExecutor>();
  ASSERT_TRUE(ex->start(*planned, start, controller::JointLimits::from(config_)).ok());

  const auto t0 = std::chrono::steady_clock::now();
  const std::uint64_t id = client->send_trajectory(t);
  struct Sample {
    double t;
    std::array<double, 3> q;
  };
  std::vector<Sample> samples;
  int skipped = 0;
  while (std::chrono::steady_clock::now() - t0 < 2.2s) {
    // The truth's time is known to within the request's round trip: a sample whose round
    // trip took long (this process descheduled on a busy machine) says nothing.
    const auto before = std::chrono::steady_clock::now();
    const auto q = truth();
    const auto after = std::chrono::steady_clock::now();
    if (after - before > 4ms) {
      ++skipped;
    } else {
      samples.push_back(
          {std::chrono::duration<double>(after - t0).count(), {q[idx[0]], q[idx[1]], q[idx[2]]}});
    }
    std::this_thread::sleep_for(10ms);
  }
  const auto r = client->wait_result(id, 3s);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->succeeded) << r->state << ": " << r->reason;
  // Ground truth lags the plan by the controller's command latency (the trajectory's
  // arrival to its first goal on the bus, which the controller reports; a slow host such as
  // qemu-user makes it tens of milliseconds) and the servo's tracking lag: take the closest
  // of the offsets up to their sum.
  const double latency = std::max(0.0, client->next_status(1s).loop().command_latency());
  const double max_lag = 0.02 + latency;
  double worst = 0;
  std::string where;
  controller::Setpoint s;
  for (const Sample& m : samples) {
    for (std::size_t i = 0; i < 3; ++i) {
      double best = 1e9;
      for (double lag = 0; lag <= max_lag; lag += 0.0025) {
        ex->sample(m.t - lag, s);
        best = std::min(best, std::abs(s.position[idx[i]] - m.q[i]));
      }
      if (best > worst) {
        worst = best;
        where = config_.joints[idx[i]].name + " at t=" + std::to_string(m.t) + " s";
      }
    }
  }
  std::printf("follow: largest gap %.4f rad (%s) over %zu samples; command latency %.1f ms\n",
              worst, where.c_str(), samples.size(), latency * 1e3);
  EXPECT_LT(worst, kFollowTolerance) << "largest gap " << worst << " rad, " << where
                                     << "; command latency " << latency * 1e3 << " ms";
  EXPECT_LT(skipped, 100) << "too few timely samples";
  const auto q = truth();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(q[idx[i]], t.points.back().positions[i], 0.005) << config_.joints[idx[i]].name;
  }
}

TEST_F(ControllerTest, AReplacementMidwayHasNoJump) {
  auto client = connect();
  client->set_stream_rate(200);
  client->set_torque(true);
  const auto q0 = truth();
  JointTrajectory a;
  a.joint_names = {"waist"};
  a.points.push_back({3.0, {q0[0] + 1.5}, {}, {}});
  JointTrajectory b;
  b.joint_names = {"waist"};
  b.points.push_back({2.0, {q0[0] - 0.5}, {}, {}});
  const std::uint64_t ida = client->send_trajectory(a);
  std::this_thread::sleep_for(1200ms);
  // Record the commanded and measured waist across the replacement.
  std::vector<std::pair<double, double>> commanded;
  std::vector<std::pair<double, double>> measured;
  std::uint64_t idb = 0;
  const auto start = std::chrono::steady_clock::now();
  std::int64_t last_stamp = 0;
  while (std::chrono::steady_clock::now() - start < 1200ms) {
    if (idb == 0 && std::chrono::steady_clock::now() - start > 300ms)
      idb = client->send_trajectory(b);
    const pb::JointState s = client->next_state(500ms);
    if (s.stamp_ns() == last_stamp) continue;
    last_stamp = s.stamp_ns();
    commanded.emplace_back(static_cast<double>(s.stamp_ns()) * 1e-9,
                           s.joints(0).commanded_position());
    // A read the waist servo missed repeats the old position; it is not a measurement.
    if (s.servos(0).responding()) {
      measured.emplace_back(static_cast<double>(s.stamp_ns()) * 1e-9, s.joints(0).position());
    }
  }
  ASSERT_GT(commanded.size(), 100U);
  const double vmax = config_.joints[0].velocity_limit;
  const double amax = config_.joints[0].acceleration_limit;
  double worst_v = 0;
  double worst_a = 0;
  for (std::size_t i = 2; i < commanded.size(); ++i) {
    const double dt1 = commanded[i].first - commanded[i - 1].first;
    const double dt0 = commanded[i - 1].first - commanded[i - 2].first;
    const double v1 = (commanded[i].second - commanded[i - 1].second) / dt1;
    const double v0 = (commanded[i - 1].second - commanded[i - 2].second) / dt0;
    worst_v = std::max(worst_v, std::abs(v1));
    worst_a = std::max(worst_a, std::abs(v1 - v0) / (0.5 * (dt0 + dt1)));
  }
  EXPECT_LE(worst_v, vmax * 1.02) << "commanded waist speed";
  EXPECT_LE(worst_a, amax * 1.5) << "commanded waist acceleration across the replacement (limit "
                                 << amax << ")";
  // The stamp is the cycle's start and the servo samples its position when the read reaches
  // it, so speeds are taken over spans of at least 25 ms to keep that jitter small.
  double worst_step = 0;
  for (std::size_t i = 0, k = 0; k < measured.size(); ++k) {
    while (i + 1 < k && measured[k].first - measured[i + 1].first >= 0.025) ++i;
    const double span = measured[k].first - measured[i].first;
    if (span < 0.025) continue;
    worst_step = std::max(worst_step, std::abs(measured[k].second - measured[i].second) / span);
  }
  EXPECT_LE(worst_step, vmax * 1.1) << "measured waist speed";
  const auto ra = client->wait_result(ida, 1s);
  ASSERT_TRUE(ra);
  EXPECT_EQ(ra->state, "PREEMPTED");
  const auto rb = client->wait_result(idb, 4s);
  ASSERT_TRUE(rb);
  EXPECT_TRUE(rb->succeeded) << rb->state << ": " << rb->reason;
}

TEST_F(ControllerTest, BadTrajectoriesAreRejectedWithTheirRuleAndTheArmStaysStill) {
  auto client = connect();
  client->set_torque(true);
  std::this_thread::sleep_for(50ms);
  const auto before = truth();
  struct Case {
    const char* what;
    JointTrajectory t;
    std::vector<std::string> expect;
  };
  const double nan = std::nan("");
  std::vector<Case> cases;
  cases.push_back({"NaN",
                   {0, {"elbow"}, {{1.0, {nan}, {}, {}}}},
                   {"waypoint 0", "elbow", "not a finite number"}});
  cases.push_back({"out of limit",
                   {0, {"elbow"}, {{1.0, {0.2}, {}, {}}, {2.0, {1.9}, {}, {}}}},
                   {"waypoint 1", "elbow", "1.9 rad exceeds upper limit 1.6232 rad"}});
  cases.push_back({"too fast",
                   {0, {"waist"}, {{0.2, {before[0] + 2.0}, {}, {}}}},
                   {"waypoint 0", "waist", "exceeds limit"}});
  cases.push_back({"non-monotonic",
                   {0, {"elbow"}, {{1.0, {0.5}, {}, {}}, {0.8, {0.6}, {}, {}}}},
                   {"waypoint 1", "time_from_start 0.8 s is not after"}});
  cases.push_back(
      {"unknown joint", {0, {"knee"}, {{1.0, {0.5}, {}, {}}}}, {"unknown joint 'knee'"}});
  cases.push_back(
      {"gripper in a trajectory", {0, {"gripper"}, {{1.0, {0.5}, {}, {}}}}, {"GripperCommand"}});
  for (const Case& c : cases) {
    try {
      client->send_trajectory(c.t);
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const CommandRejected& e) {
      EXPECT_EQ(e.code(), pb::INVALID_ARGUMENT) << c.what;
      for (const std::string& s : c.expect) {
        EXPECT_NE(std::string(e.what()).find(s), std::string::npos)
            << c.what << ": '" << e.what() << "' lacks '" << s << "'";
      }
    }
  }
  std::this_thread::sleep_for(100ms);
  const auto after = truth();
  for (std::size_t j = 0; j < config_.arm_joint_count(); ++j) {
    EXPECT_NEAR(after[j], before[j], 2e-3) << config_.joints[j].name << " moved";
  }
}

TEST_F(ControllerTest, AKilledClientBringsTheArmToRestPromptly) {
  // Given a client process that starts a long waist move and is then killed
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(ready[0]);
    try {
      host::ControllerClient c("127.0.0.1", port_, "doomed");
      c.set_torque(true);
      JointTrajectory t;
      t.joint_names = {"waist"};
      t.points.push_back({2.5, {2.4}, {}, {}});
      c.send_trajectory(t);
      const char ok = 'k';
      (void)!::write(ready[1], &ok, 1);
      ::pause();
    } catch (...) {
    }
    ::_exit(1);
  }
  ::close(ready[1]);
  char got = 0;
  ASSERT_EQ(::read(ready[0], &got, 1), 1);
  ::close(ready[0]);
  // Wait until the waist is well into the move (mid-move it reaches 1.4 rad/s).
  double moving = 0;
  const auto wait_start = std::chrono::steady_clock::now();
  while (moving < 0.8 && std::chrono::steady_clock::now() - wait_start < 2s) {
    moving = std::abs(truth_velocity()[0]);
    std::this_thread::sleep_for(5ms);
  }
  ::kill(child, SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  ::waitpid(child, nullptr, 0);
  // Then the waist comes to rest within the stated time: the disconnect is seen at once
  // and braking at the acceleration limit takes v / a.
  const double brake = moving / config_.joints[0].acceleration_limit;
  const double stated = brake + 0.25;
  // At rest: below 1 mrad/s in three samples in a row.
  double rest_after = -1;
  int still = 0;
  double first_still = 0;
  while (std::chrono::steady_clock::now() - killed < 3s) {
    const double v = std::abs(truth_velocity()[0]);
    const double el =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
    if (v < 1e-3) {
      if (still++ == 0) first_still = el;
      if (still == 3) {
        rest_after = first_still;
        break;
      }
    } else {
      still = 0;
    }
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_GE(moving, 0.8) << "the waist should have been moving when the client died";
  ASSERT_GE(rest_after, 0) << "the waist never came to rest";
  EXPECT_LT(rest_after, stated) << "at rest after " << rest_after << " s; braking from " << moving
                                << " rad/s takes " << brake << " s";
  const double q = truth()[0];
  std::this_thread::sleep_for(200ms);
  EXPECT_NEAR(truth()[0], q, 2e-3) << "it stays at rest";
  EXPECT_LT(q, 2.3) << "it did not finish the move";
}

TEST_F(ControllerTest, AnInjectedOverloadAbortsMotionAndNamesTheServo) {
  auto client = connect();
  client->set_torque(true);
  JointTrajectory t;
  t.joint_names = {"waist", "elbow"};
  t.points.push_back({3.0, {1.0, 0.5}, {}, {}});
  const std::uint64_t id = client->send_trajectory(t);
  std::this_thread::sleep_for(500ms);
  hil_control_->inject_hardware_error(4, dxl::hw_error::kOverload);
  const auto r = client->wait_result(id, 2s);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->state, "ABORTED");
  EXPECT_NE(r->reason.find("servo 4"), std::string::npos) << r->reason;
  EXPECT_NE(r->reason.find("overload"), std::string::npos) << r->reason;
  std::this_thread::sleep_for(100ms);
  const pb::JointState s = client->next_state(1s);
  bool reported = false;
  for (const auto& h : s.servos()) {
    if (h.id() == 4) {
      reported = true;
      EXPECT_EQ(h.hardware_error(), dxl::hw_error::kOverload);
      EXPECT_EQ(h.hardware_error_text(), "overload");
    }
  }
  EXPECT_TRUE(reported);
  // The rest holds still.
  const double waist = truth()[0];
  std::this_thread::sleep_for(600ms);
  EXPECT_NEAR(truth()[0], waist, 1e-3);
}

TEST_F(ControllerTest, ASilentCommanderMeetsTheWatchdog) {
  // Given a commander moving the waist over 3 s, whose heartbeats stop once it is moving
  auto client = connect();
  client->set_torque(true);
  JointTrajectory t;
  t.joint_names = {"waist"};
  t.points.push_back({3.0, {truth()[0] + 2.0}, {}, {}});
  const std::uint64_t id = client->send_trajectory(t);
  std::this_thread::sleep_for(500ms);
  client->stop_heartbeat();
  const auto silent = std::chrono::steady_clock::now();
  // Then the trajectory is stopped for the silence, within the watchdog timeout and a margin
  const auto r = client->wait_result(id, 3s);
  const double after =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - silent).count();
  ASSERT_TRUE(r) << "no result within 3 s of silence";
  EXPECT_EQ(r->state, "ABORTED") << r->reason;
  EXPECT_EQ(r->reason, "the commanding client went silent: stopped");
  EXPECT_LT(after, config_.controller.watchdog_timeout + 0.4)
      << "stopped " << after << " s after the last heartbeat";
  // And the waist comes to rest short of the goal
  std::this_thread::sleep_for(800ms);
  const double q = truth()[0];
  std::this_thread::sleep_for(200ms);
  EXPECT_NEAR(truth()[0], q, 2e-3) << "at rest";
  EXPECT_LT(q, t.points.back().positions[0] - 0.1) << "it did not finish the move";
}

TEST_F(ControllerTest, HoldsItsLoopRate) {
  // Given the arm holding with torque on; when the loop runs for 5 s
  auto client = connect();
  client->set_torque(true);
  std::this_thread::sleep_for(300ms);
  const pb::ControllerStatus before = client->status();
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(5s);
  const pb::ControllerStatus after = client->status();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Then it keeps its rate: the figure is printed (scripts under qemu report it)
  const double cycles = static_cast<double>(after.loop().cycles() - before.loop().cycles());
  const double overruns = static_cast<double>(after.loop().overruns() - before.loop().overruns());
  const double rate = after.loop().rate();
  std::printf(
      "loop rate: %.1f Hz measured over %.1f s (configured %.0f Hz); overruns %.0f of %.0f "
      "cycles; jitter p99 %.3f ms, max %.3f ms; longest cycle %.3f ms\n",
      cycles / elapsed, elapsed, rate, overruns, cycles, after.loop().jitter_p99() * 1e3,
      after.loop().jitter_max() * 1e3, after.loop().cycle_time_max() * 1e3);
  EXPECT_NEAR(cycles / elapsed, rate, rate * 0.03) << cycles << " cycles in " << elapsed << " s";
  EXPECT_LT(overruns, 0.02 * cycles) << overruns << " overruns";
  EXPECT_EQ(after.lifecycle(), pb::ControllerStatus::ACTIVE) << after.fault_reason();
}

TEST_F(ControllerTest, WithOnePercentCorruptedBytesTheLoopKeepsItsRateAndCountsErrors) {
  auto client = connect();
  client->set_torque(true);
  std::this_thread::sleep_for(200ms);
  const pb::ControllerStatus before = client->status();
  hil_control_->set_faults({.seed = 11, .corrupt_byte_fraction = 0.01});
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(3s);
  const pb::ControllerStatus after = client->status();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  hil_control_->clear_faults();
  const double cycles = static_cast<double>(after.loop().cycles() - before.loop().cycles());
  const double rate = after.loop().rate();
  EXPECT_NEAR(cycles / elapsed, rate, rate * 0.03) << cycles << " cycles in " << elapsed << " s";
  EXPECT_NEAR(after.loop().period_mean(), 1.0 / rate, 0.02 / rate);
  const double overruns = static_cast<double>(after.loop().overruns() - before.loop().overruns());
  EXPECT_LT(overruns, 0.01 * cycles)
      << overruns << " overruns; longest cycle " << after.loop().cycle_time_max() * 1e3
      << " ms; jitter p99 " << after.loop().jitter_p99() * 1e3 << " ms, max "
      << after.loop().jitter_max() * 1e3 << " ms; fast read "
      << after.loop().using_fast_sync_read();
  EXPECT_GT(after.loop().crc_errors() + after.loop().read_timeouts(),
            before.loop().crc_errors() + before.loop().read_timeouts())
      << "errors counted";
  EXPECT_EQ(after.lifecycle(), pb::ControllerStatus::ACTIVE) << after.fault_reason();
}

TEST_F(ControllerTest, OneClientAtATimeHoldsTheCommandLock) {
  auto first = connect("first");
  try {
    auto second = connect("second");
    FAIL() << "a second commander was accepted";
  } catch (const CommandRejected& e) {
    EXPECT_EQ(e.code(), pb::LOCKED);
    EXPECT_NE(std::string(e.what()).find("'first'"), std::string::npos) << e.what();
  }
  auto observer = connect("observer", false);
  EXPECT_GT(observer->state().joints_size(), 0);
  try {
    observer->set_torque(true);
    FAIL() << "an observer commanded";
  } catch (const CommandRejected& e) {
    EXPECT_EQ(e.code(), pb::LOCKED);
  }
  EXPECT_EQ(observer->status().command_client(), "first");
  first.reset();  // dropping the client releases the lock
  std::this_thread::sleep_for(100ms);
  auto third = connect("third");
  EXPECT_NO_THROW(third->set_torque(true));
}

TEST_F(ControllerTest, StateIsStreamedWithAgeAndHealth) {
  auto client = connect("observer", false);
  // Voltage and temperature are read one servo a tenth of a second: the first round takes
  // 0.7 s; a loaded machine is given up to 3 s for it.
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    const pb::JointState s = client->next_state(1s);
    bool whole = s.servos_size() == 7;
    for (const auto& h : s.servos()) whole = whole && h.voltage() > 0.0;
    if (whole) break;
    const auto waited = std::chrono::steady_clock::now() - start;
    ASSERT_LT(waited, 3s) << "after " << std::chrono::duration<double>(waited).count()
                          << " s a servo's health is still unread: " << s.DebugString();
  }
  // One state is one bus read; a loaded machine may lose a single read now and then, which
  // the state reports honestly. Health is judged over a stretch of states.
  constexpr int kStates = 20;
  std::map<std::uint32_t, int> answered;
  std::map<std::uint32_t, std::uint32_t> worst_run;
  for (int n = 0; n < kStates; ++n) {
    const pb::JointState s = client->next_state(1s);
    ASSERT_EQ(s.joints_size(), 6);
    ASSERT_EQ(s.servos_size(), 7);
    if (n == kStates - 1) {
      EXPECT_LT(s.age(), 0.05);
    }
    for (const auto& h : s.servos()) {
      answered[h.id()] += h.responding() ? 1 : 0;
      worst_run[h.id()] = std::max(worst_run[h.id()], h.consecutive_misses());
      EXPECT_EQ(h.responding(), h.consecutive_misses() == 0)
          << "servo " << h.id() << " misses " << h.consecutive_misses();
      EXPECT_NEAR(h.voltage(), 12.0, 0.5) << "servo " << h.id();
      EXPECT_GT(h.temperature(), 0U) << "servo " << h.id();
    }
  }
  for (const auto& [id, n] : answered) {
    EXPECT_GE(n, kStates - 3) << "servo " << id << " answered " << n << " of " << kStates
                              << " reads; longest run of misses " << worst_run[id];
  }
  const pb::ControllerStatus st = client->status();
  EXPECT_EQ(st.lifecycle(), pb::ControllerStatus::TORQUE_OFF);
  EXPECT_GT(st.loop().cycles(), 100U);
}

TEST(ControllerCommandLine, HelpExplainsEveryOption) {
  ChildProcess p(controller_exe(), {"--help"});
  (void)p.wait_for_line("@@never@@", 3s);
  for (const char* option :
       {"--config", "--port", "--baud", "--listen", "--rate", "--no-realtime"}) {
    EXPECT_NE(p.output().find(option), std::string::npos) << option << " missing from --help:\n"
                                                          << p.output();
  }
}

TEST(ControllerCommandLine, ABadPortIsAClearError) {
  TempDir dir;
  ChildProcess p(controller_exe(), {"--port", dir.path() + "/nothing"});
  (void)p.wait_for_line("@@never@@", 2s);
  EXPECT_EQ(p.stop(), 1);
}

TEST(ControllerCommandLine, ARateAboveTheBusLimitIsRefusedNamingTheLimit) {
  // Given the arm description at 1 Mbps, whose wire limit the bus master computes
  const ArmConfig config = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  const double limit = controller::max_loop_rate(config);
  ASSERT_GT(limit, 500.0);
  ASSERT_LT(limit, 1000.0);
  // When the controller is asked for 1000 Hz
  TempDir dir;
  ChildProcess p(controller_exe(),
                 {"--config", std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml", "--port",
                  dir.path() + "/nothing", "--rate", "1000"},
                 true);
  (void)p.wait_for_line("@@never@@", 2s);
  // Then it refuses before touching the port, naming the value and the computed limit
  EXPECT_EQ(p.stop(), 1) << p.output();
  const std::string at_most = "so at most " + std::to_string(static_cast<int>(limit)) + " Hz";
  EXPECT_NE(p.output().find("--rate 1000 Hz is above what the bus carries"), std::string::npos)
      << p.output();
  EXPECT_NE(p.output().find(at_most), std::string::npos) << at_most << "\n" << p.output();
}

TEST(ControllerCommandLine, BaudZeroIsAnErrorNamingTheValue) {
  TempDir dir;
  ChildProcess p(controller_exe(), {"--port", dir.path() + "/nothing", "--baud", "0"}, true);
  (void)p.wait_for_line("@@never@@", 2s);
  EXPECT_NE(p.stop(), 0) << p.output();
  EXPECT_NE(p.output().find("--baud"), std::string::npos) << p.output();
  EXPECT_NE(p.output().find("Value 0 not in range 1200"), std::string::npos) << p.output();
  EXPECT_EQ(p.output().find("listening"), std::string::npos) << p.output();
}

TEST(ControllerBinary, LinksNoOpenCvAndNoHostCode) {
  const std::string exe = ARMLAB_CONTROLLER_EXE;
  const auto run = [](const std::string& cmd) {
    std::string out;
    FILE* f = ::popen(cmd.c_str(), "r");
    if (f == nullptr) return out;
    char buf[4096];
    std::size_t n = 0;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
    ::pclose(f);
    return out;
  };
  const std::string libs = run("ldd '" + exe + "'");
  ASSERT_NE(libs.find("libc.so"), std::string::npos) << libs;
  EXPECT_EQ(libs.find("opencv"), std::string::npos) << libs;
  const std::string symbols = run("nm -C '" + exe + "' 2>/dev/null");
  ASSERT_GT(symbols.size(), 1000U);
  EXPECT_EQ(symbols.find("armlab::host::"), std::string::npos);
  EXPECT_EQ(symbols.find("armlab::hil::"), std::string::npos);
}

}  // namespace
}  // namespace armlab::test
