// The joint planner: synchronised rest-to-rest moves within the limits, as short as they allow.
#include "armlab/host/motion/planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "armlab/common/error.hpp"
#include "armlab/controller/trajectory.hpp"
#include "armlab/host/motion/pick_place.hpp"
#include "armlab/host/motion/profile.hpp"

namespace armlab::host {
namespace {

const ArmConfig& config() {
  static const ArmConfig c = load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  return c;
}

// The planned waypoints as the controller's trajectory (cubic Hermite, all arm joints).
std::unique_ptr<controller::Trajectory> to_controller(const TimedMove& m) {
  auto t = std::make_unique<controller::Trajectory>();
  t->joints = config().arm_joint_count();
  t->interpolation = controller::Interpolation::kCubicHermite;
  t->size = m.trajectory.points.size();
  for (std::size_t j = 0; j < t->joints; ++j) t->active[j] = true;
  for (std::size_t k = 0; k < t->size; ++k) {
    t->points[k].time = m.trajectory.points[k].time_from_start;
    for (std::size_t j = 0; j < t->joints; ++j) {
      t->points[k].position[j] = m.trajectory.points[k].positions[j];
      t->points[k].velocity[j] = m.trajectory.points[k].velocities[j];
    }
  }
  return t;
}

// Runs the planned waypoints through the controller's own validation and executor.
void check_in_controller(const TimedMove& m, const std::vector<double>& from, double& worst_v_ratio,
                         double& worst_a_ratio, double* worst_j_ratio = nullptr) {
  auto t = to_controller(m);
  const auto limits = controller::JointLimits::from(config());
  ASSERT_TRUE(controller::validate_waypoints(*t, limits, 0.005).ok())
      << controller::describe(controller::validate_waypoints(*t, limits, 0.005), config());
  controller::Setpoint start;
  for (std::size_t j = 0; j < t->joints; ++j) start.position[j] = from[j];
  auto ex = std::make_unique<controller::TrajectoryExecutor>();
  const auto r = ex->start(*t, start, limits);
  ASSERT_TRUE(r.ok()) << controller::describe(r, config());
  controller::Setpoint prev;
  constexpr double kDt = 0.001;
  for (int k = 0; k * kDt <= m.duration + 0.01; ++k) {
    controller::Setpoint p;
    ex->sample(k * kDt, p);
    for (std::size_t j = 0; j < t->joints; ++j) {
      worst_v_ratio = std::max(worst_v_ratio, std::abs(p.velocity[j]) / limits.velocity[j]);
      worst_a_ratio = std::max(worst_a_ratio, std::abs(p.acceleration[j]) / limits.acceleration[j]);
      if (worst_j_ratio != nullptr && k > 0) {
        const double jerk = (p.acceleration[j] - prev.acceleration[j]) / kDt;
        *worst_j_ratio = std::max(*worst_j_ratio, std::abs(jerk) / config().joints[j].jerk_limit);
      }
    }
    prev = p;
  }
}

TEST(JointPlanner, RandomMovesRespectTheLimitsAndReportTheirLowerBound) {
  const JointPlanner planner(config());
  std::mt19937 rng(4);
  for (int n = 0; n < 200; ++n) {
    std::vector<double> a, b;
    for (std::size_t j = 0; j < config().arm_joint_count(); ++j) {
      std::uniform_real_distribution<double> u(config().joints[j].lower, config().joints[j].upper);
      a.push_back(u(rng));
      b.push_back(u(rng));
    }
    const TimedMove m = planner.plan({a, b});
    // No move beats the slowest joint alone at the full limits.
    EXPECT_GE(m.duration, m.lower_bound - 1e-9) << "move " << n;
    double wv = 0, wa = 0, wj = 0;
    check_in_controller(m, a, wv, wa, &wj);
    // Within the planner's 90 % of the limits, and as short as the path allows: some joint
    // is at 90 % of its velocity or acceleration limit. The controller's cubic Hermite
    // segments reproduce the jerk-limited profile, so the jerk stays in its limit too.
    EXPECT_LE(wv, 0.9 + 1e-6) << "move " << n;
    EXPECT_LE(wa, 0.9 + 1e-6) << "move " << n;
    EXPECT_LE(wj, 0.9 + 1e-3) << "move " << n << ": jerk / limit";
    EXPECT_GE(std::max(wv, wa), 0.9 - 1e-3)
        << "move " << n << ": no limit reached, it could be faster";
    // It ends exactly at the goal, at rest.
    for (std::size_t j = 0; j < b.size(); ++j)
      EXPECT_EQ(m.trajectory.points.back().positions[j], b[j]);
  }
}

TEST(JointPlanner, AReportedRestToRestMove) {
  // The waist alone at 90 % of its limits (3.14 rad/s, 8 rad/s^2, 40 rad/s^3): v 2.826,
  // a 7.2, j 36, so each jerk phase lasts a / j = 0.2 s.
  // Over 1 rad it does not reach full speed but reaches full acceleration
  // (1 >= 2 a^3 / j^2 = 0.576): the speed-up lasts Ta = 0.1 + sqrt(0.01 + 1 / 7.2)
  // = 0.485861 s and the move 2 Ta = 0.971722 s. At the full limits (a / j = 0.2 s too,
  // 1 >= 2 * 8^3 / 40^2 = 0.64): 2 (0.1 + sqrt(0.01 + 1 / 8)) = 0.934847 s.
  // Over 2 rad it cruises: d / v + v / a + a / j = 2 / 2.826 + 2.826 / 7.2 + 0.2
  // = 1.300214 s, against 2 / 3.14 + 3.14 / 8 + 0.2 = 1.229443 s.
  const JointPlanner planner(config());
  const TimedMove m = planner.plan({{0, 0, 0, 0, 0}, {1, 0, 0, 0, 0}});
  EXPECT_NEAR(m.duration, 2 * (0.1 + std::sqrt(0.01 + 1 / 7.2)), 1e-9);
  EXPECT_NEAR(m.duration, 0.971722, 1e-6);
  EXPECT_NEAR(m.lower_bound, 2 * (0.1 + std::sqrt(0.01 + 1 / 8.0)), 1e-9);
  const TimedMove l = planner.plan({{-1, 0, 0, 0, 0}, {1, 0, 0, 0, 0}});
  EXPECT_NEAR(l.duration, 2 / 2.826 + 2.826 / 7.2 + 0.2, 1e-9);
  EXPECT_NEAR(l.lower_bound, 2 / 3.14 + 3.14 / 8.0 + 0.2, 1e-9);
}

TEST(JerkLimitedProfile, EveryCaseStartsAndEndsAtRestWithinItsLimits) {
  struct Case {
    double d, v, a, j;
    const char* what;
  };
  for (const Case c : {Case{2, 2.826, 7.2, 36, "cruise, full acceleration"},
                       Case{1, 2.826, 7.2, 36, "no cruise, full acceleration"},
                       Case{0.1, 2.826, 7.2, 36, "no cruise, acceleration not reached"},
                       Case{5, 1, 10, 5, "cruise, the jerk limits the acceleration"},
                       Case{1e-6, 3, 8, 40, "a tiny move"}}) {
    const JerkLimitedProfile p(c.d, c.v, c.a, c.j);
    EXPECT_EQ(p.at(0).s, 0) << c.what;
    EXPECT_NEAR(p.at(p.duration()).s, c.d, 1e-12) << c.what;
    double worst_v = 0, worst_a = 0, worst_j = 0, last_s = 0;
    ProfileSample prev = p.at(0);
    const double dt = p.duration() / 20000;
    for (int k = 1; k <= 20000; ++k) {
      const ProfileSample q = p.at(k * dt);
      // Position, speed and acceleration are continuous and consistent (finite differences).
      EXPECT_NEAR((q.s - prev.s) / dt, 0.5 * (q.ds + prev.ds), 1e-3 * c.v + 1e-9) << c.what;
      EXPECT_GE(q.s, last_s - 1e-15) << c.what << ": s went back at t " << k * dt;
      worst_v = std::max(worst_v, q.ds);
      worst_a = std::max(worst_a, std::abs(q.dds));
      worst_j = std::max(worst_j, std::abs(q.dds - prev.dds) / dt);
      last_s = q.s;
      prev = q;
    }
    EXPECT_LE(worst_v, c.v * (1 + 1e-9)) << c.what;
    EXPECT_LE(worst_a, c.a * (1 + 1e-9)) << c.what;
    EXPECT_LE(worst_j, c.j * (1 + 1e-6)) << c.what;
    EXPECT_NEAR(worst_v, p.peak_speed(), 1e-3 * c.v) << c.what;
    // One of the limits binds: v, a or, when neither is reached, the jerk.
    EXPECT_TRUE(p.peak_speed() > c.v * (1 - 1e-9) || p.peak_acceleration() > c.a * (1 - 1e-9) ||
                worst_j > c.j * (1 - 1e-3))
        << c.what;
  }
  EXPECT_THROW(JerkLimitedProfile(1, 0, 1, 1), Error);
  EXPECT_THROW(JerkLimitedProfile(-1, 1, 1, 1), Error);
}

TEST(JointPlanner, AGoalOutsideTheLimitsIsRefusedByName) {
  const JointPlanner planner(config());
  try {
    (void)planner.plan({{0, 0, 0, 0, 0}, {0, 0, 1.9, 0, 0}});
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("elbow 1.9 rad is outside"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace armlab::host

namespace armlab::host {
namespace {

TEST(CartesianPlanner, ADescentStaysOnTheStraightLineWithinHalfAMillimetre) {
  // Given the tool pointing down 100 mm above a board point, when it descends to 20 mm
  const InverseKinematics ik(config());
  IkTarget above;
  above.position = Eigen::Vector3d(0.25, 0.05, 0.10);
  above.pitch = kPi / 2;
  above.roll = 0.3;
  const auto start = ik.solve(above, kin::JointAngles{}).solutions.front().q;
  IkTarget below = above;
  below.position.z() = 0.02;
  const CartesianPlanner planner(config());
  const std::vector<double> from(start.begin(), start.end());
  const TimedMove m = planner.line(from, below);
  ASSERT_GT(m.trajectory.points.size(), 50U);
  // Then the controller's own executor, sampled every millisecond, keeps the tool on the line
  double wv = 0, wa = 0;
  check_in_controller(m, from, wv, wa);
  EXPECT_LE(wv, 0.8 + 1e-3);
  EXPECT_LE(wa, 0.8 + 0.05) << "the joints' acceleration along the line";
  auto t = to_controller(m);
  controller::Setpoint s0;
  for (std::size_t j = 0; j < t->joints; ++j) s0.position[j] = from[j];
  auto ex = std::make_unique<controller::TrajectoryExecutor>();
  ASSERT_TRUE(ex->start(*t, s0, controller::JointLimits::from(config())).ok());
  const kin::ArmKinematics fk(config());
  double worst = 0;
  for (double time = 0; time <= m.duration; time += 0.001) {
    controller::Setpoint p;
    ex->sample(time, p);
    kin::JointAngles q{};
    for (std::size_t j = 0; j < q.size(); ++j) q[j] = p.position[j];
    const Eigen::Vector3d x = fk.fk(q).translation();
    const Eigen::Vector3d off = x - above.position;
    const Eigen::Vector3d along = (below.position - above.position).normalized();
    worst = std::max(worst, (off - off.dot(along) * along).norm());
  }
  EXPECT_LT(worst, 0.5e-3) << "largest distance from the line " << worst * 1e3 << " mm";
  EXPECT_NEAR((fk.fk([&] {
                   kin::JointAngles q{};
                   for (std::size_t j = 0; j < q.size(); ++j)
                     q[j] = m.trajectory.points.back().positions[j];
                   return q;
                 }())
                   .translation() -
               below.position)
                  .norm(),
              0.0, 1e-6);
}

TEST(CartesianPlanner, RandomVerticalLinesUseTheLimitsTheyAreGivenAndNoMore) {
  // Descents and lifts over the board at straight-down and tilted grasps: the controller's
  // executor, sampled every millisecond, keeps every joint within the planner's 80 % of its
  // velocity, acceleration and jerk limits, and some joint reaches one of them (the line is
  // as short as its path allows, not a fixed share of the limits).
  const InverseKinematics ik(config());
  const CartesianPlanner planner(config());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(0.12, 0.32), uy(-0.25, 0.25), uz(0.02, 0.10),
      ulen(0.01, 0.16), upitch(1.0, kPi / 2), uroll(-1.5, 1.5);
  int planned = 0;
  for (int n = 0; n < 200; ++n) {
    IkTarget low;
    low.position = Eigen::Vector3d(ux(rng), uy(rng), uz(rng));
    low.pitch = upitch(rng);
    low.roll = uroll(rng);
    IkTarget high = low;
    high.position.z() += ulen(rng);
    kin::JointAngles start{};
    try {
      start = ik.solve(n % 2 == 0 ? high : low, kin::JointAngles{}).solutions.front().q;
    } catch (const Error&) {
      continue;
    }
    const std::vector<double> from(start.begin(), start.end());
    TimedMove m;
    try {
      m = planner.line(from, n % 2 == 0 ? low : high);
    } catch (const Error&) {
      continue;  // out of reach on the way
    }
    ++planned;
    double wv = 0, wa = 0;
    check_in_controller(m, from, wv, wa);
    // The jerk of the planned motion, from the waypoints' velocities (the executor's cubic
    // segments between 1 mm waypoints step the acceleration at each one, which a line's
    // motion does not), where the waypoints are about evenly spaced in time (central
    // differences over uneven steps are biased: near the ends a step lasts up to 0.1 s).
    const auto& pts = m.trajectory.points;
    const auto gap = [&](std::size_t i) {
      return pts[i + 1].time_from_start - pts[i].time_from_start;
    };
    double wj = 0;
    for (std::size_t k = 2; k + 2 < pts.size(); ++k) {
      const double g[] = {gap(k - 2), gap(k - 1), gap(k), gap(k + 1)};
      if (*std::max_element(g, g + 4) > 1.2 * *std::min_element(g, g + 4)) continue;
      for (std::size_t j = 0; j < from.size(); ++j) {
        const auto acc = [&](std::size_t i) {
          return (pts[i + 1].velocities[j] - pts[i - 1].velocities[j]) /
                 (pts[i + 1].time_from_start - pts[i - 1].time_from_start);
        };
        const double jerk =
            (acc(k + 1) - acc(k - 1)) / (pts[k + 1].time_from_start - pts[k - 1].time_from_start);
        wj = std::max(wj, std::abs(jerk) / config().joints[j].jerk_limit);
      }
    }
    EXPECT_LE(wv, 0.8 + 1e-3) << "line " << n;
    EXPECT_LE(wa, 0.8 + 0.02) << "line " << n;
    EXPECT_LE(wj, 0.8 + 0.1) << "line " << n << ": jerk / limit";
    // (the jerk that binds may be at an end, which the estimate above skips)
    EXPECT_GE(std::max({wv, wa, wj}), 0.8 - 0.15)
        << "line " << n << ": v " << wv << " a " << wa << " j " << wj
        << " of the limits: it could be faster";
    EXPECT_GE(m.duration, m.lower_bound - 1e-9) << "line " << n;
    EXPECT_NEAR(m.lower_bound / m.duration, std::cbrt(0.8), 0.11) << "line " << n;
  }
  EXPECT_GE(planned, 130);
}

TEST(CartesianPlanner, ALineThroughAnUnreachablePointIsRefusedNamingTheStep) {
  const InverseKinematics ik(config());
  IkTarget a;
  a.position = Eigen::Vector3d(0.30, 0.0, 0.05);
  a.pitch = kPi / 2;
  const auto start = ik.solve(a, kin::JointAngles{}).solutions.front().q;
  IkTarget far = a;
  far.position.x() = 0.60;
  const CartesianPlanner planner(config());
  try {
    (void)planner.line(std::vector<double>(start.begin(), start.end()), far);
    FAIL() << "accepted";
  } catch (const Error& e) {
    // Near full reach the elbow straightens fast (a singularity), then the reach ends: either
    // way the refusal names the step.
    const std::string what = e.what();
    EXPECT_NE(what.find("step "), std::string::npos) << what;
    EXPECT_TRUE(what.find("beyond reach") != std::string::npos ||
                what.find("would jump") != std::string::npos)
        << what;
  }
}

}  // namespace
}  // namespace armlab::host

namespace armlab::host {
namespace {

kin::JointAngles home_angles() {
  kin::JointAngles q{};
  for (std::size_t j = 0; j < q.size(); ++j) q[j] = config().home[j];
  return q;
}

std::vector<double> vec(const kin::JointAngles& q) {
  return {q.begin(), q.end()};
}

// Every move of a plan within the controller's validation and the planners' margins, and
// the tool's height along each joint move (sampled through the controller's executor).
void check_plan(const PickPlacePlan& plan, const kin::JointAngles& start, double& lowest_transit) {
  const kin::ArmKinematics fk(config());
  kin::JointAngles q = start;
  lowest_transit = 1e9;
  for (const PlanStep& s : plan.steps) {
    if (s.kind == PlanStep::Kind::kMove && !s.move.trajectory.points.empty()) {
      double wv = 0, wa = 0;
      check_in_controller(s.move, vec(q), wv, wa);
      EXPECT_LE(wv, 0.9 + 1e-3) << s.label;
      EXPECT_LE(wa, 0.9 + 0.05) << s.label;
      if (s.label == "approach") {
        for (const TrajectoryPoint& p : s.move.trajectory.points) {
          kin::JointAngles m{};
          for (std::size_t j = 0; j < m.size(); ++j) m[j] = p.positions[j];
          lowest_transit = std::min(lowest_transit, fk.fk_world(m).translation().z());
        }
      }
    }
    q = s.end;
  }
}

std::string kinds(const PickPlacePlan& plan) {
  std::string out;
  for (const PlanStep& s : plan.steps) out += (out.empty() ? "" : " ") + s.label;
  return out;
}

TEST(PickPlacePlanner, APickOpensApproachesDescendsClosesAndLiftsOverTheBlock) {
  const PickPlacePlanner planner(config());
  const kin::ArmKinematics fk(config());
  PickTarget block;
  block.top_centre = {0.15, 0.20, 0.025};
  block.yaw = 0.3;
  block.size = 0.025;
  const PickPlacePlan plan = planner.pick(home_angles(), block);
  EXPECT_EQ(kinds(plan), "open approach descend close lift");
  EXPECT_NEAR(plan.pitch, kPi / 2, 1e-9) << plan.note;
  double lowest = 0;
  check_plan(plan, home_angles(), lowest);
  const auto& steps = plan.steps;
  // At the close the tool point is at the block's centre height under its top-face centre.
  const Eigen::Isometry3d at = fk.fk_world(steps[3].end);
  EXPECT_LT((at.translation() - Eigen::Vector3d(0.15, 0.20, 0.0125)).norm(), 1e-6)
      << at.translation().transpose();
  // Pointing down, the fingers closing across two faces: the tool's y axis (the closing
  // direction) at the block's yaw modulo a quarter turn.
  EXPECT_NEAR(at.linear()(2, 0), -1.0, 1e-9);
  const double closing = std::atan2(at.linear()(1, 1), at.linear()(0, 1));
  EXPECT_NEAR(std::remainder(closing - block.yaw, kPi / 2), 0.0, 1e-6) << closing;
  // The descent and the lift are vertical within 0.5 mm, from 60 mm above the grasp point
  // (0.0725 m, under the 0.12 m safe height: so from 0.12 m).
  for (const std::size_t i : {std::size_t{2}, std::size_t{4}}) {
    for (const TrajectoryPoint& p : steps[i].move.trajectory.points) {
      kin::JointAngles m{};
      for (std::size_t j = 0; j < m.size(); ++j) m[j] = p.positions[j];
      const Eigen::Vector3d x = fk.fk_world(m).translation();
      EXPECT_LT(std::hypot(x.x() - 0.15, x.y() - 0.20), 0.5e-3) << steps[i].label;
    }
  }
  EXPECT_NEAR(fk.fk_world(steps[1].end).translation().z(), 0.12, 1e-6);
  EXPECT_NEAR(fk.fk_world(steps[4].end).translation().z(), 0.12, 1e-6);
  EXPECT_GT(plan.motion_time, 0.5);
}

TEST(PickPlacePlanner, ACubeTurnedNearlyAQuarterIsTakenByItsNearerFaces) {
  // A cube at yaw 80 degrees is the same as one at -10: the wrist turns 10 degrees, not 80.
  const PickPlacePlanner planner(config());
  PickTarget a, b;
  a.top_centre = b.top_centre = {0.0, 0.25, 0.025};
  a.yaw = 80 * kPi / 180;
  b.yaw = -10 * kPi / 180;
  const double wa = planner.pick(home_angles(), a).steps[3].end[4];
  const double wb = planner.pick(home_angles(), b).steps[3].end[4];
  EXPECT_NEAR(wa, wb, 1e-9);
  EXPECT_LT(std::abs(wa), 0.2) << "wrist_rotate " << wa;
}

TEST(PickPlacePlanner, AFarBlockIsTakenWithATiltedGraspAndSaysSo) {
  const PickPlacePlanner planner(config());
  const kin::ArmKinematics fk(config());
  PickTarget far;
  far.top_centre = {0.0, 0.42, 0.025};
  const PickPlacePlan plan = planner.pick(home_angles(), far);
  EXPECT_LT(plan.pitch, kPi / 2 - 0.05);
  EXPECT_NE(plan.note.find("pitch"), std::string::npos) << plan.note;
  EXPECT_LT(
      (fk.fk_world(plan.steps[3].end).translation() - Eigen::Vector3d(0, 0.42, 0.0125)).norm(),
      1e-6);
  PickTarget beyond;
  beyond.top_centre = {0.0, 0.70, 0.025};
  try {
    (void)planner.pick(home_angles(), beyond);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("pick at (0.0, 700.0, 25.0) mm"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("beyond reach"), std::string::npos) << e.what();
  }
}

TEST(PickPlacePlanner, PickAndPlaceOntoAStackTransitsAboveTheSafeHeight) {
  // From the left of the board to the top of a block on the right: the transit between
  // them never dips more than the clearance under the safe height.
  const PickPlacePlanner planner(config());
  const kin::ArmKinematics fk(config());
  PickTarget block;
  block.top_centre = {-0.20, 0.15, 0.025};
  block.size = 0.025;
  PlaceTarget stack;
  stack.surface = {0.20, 0.25, 0.025};  // on a 25 mm block
  stack.yaw = 0.5;
  const PickPlacePlan plan = planner.pick_and_place(home_angles(), block, stack);
  EXPECT_EQ(kinds(plan), "open approach descend close lift approach descend open retreat");
  double lowest = 0;
  check_plan(plan, home_angles(), lowest);
  EXPECT_GE(lowest, planner.options().safe_height - planner.options().transit_clearance)
      << "lowest tool height on a transit " << lowest;
  // Released with the block's bottom 3 mm over the stack: the tool 12.5 + 3 mm above it.
  const Eigen::Vector3d release = fk.fk_world(plan.steps[7].end).translation();
  EXPECT_LT((release - Eigen::Vector3d(0.20, 0.25, 0.025 + 0.0125 + 0.003)).norm(), 1e-6)
      << release.transpose();
}

}  // namespace
}  // namespace armlab::host
