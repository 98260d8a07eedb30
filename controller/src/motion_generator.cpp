#include "armlab/controller/motion_generator.hpp"

#include <algorithm>
#include <cmath>

namespace armlab::controller {

namespace {
double seconds(MotionGenerator::Clock::time_point a, MotionGenerator::Clock::time_point b) {
  return std::chrono::duration<double>(a - b).count();
}
}  // namespace

TrajectoryEvent MotionGenerator::event(TrajectoryEvent::State state,
                                       TrajectoryEvent::Reason reason) const noexcept {
  TrajectoryEvent e;
  e.id = executor_ != nullptr ? executor_->trajectory().id : 0;
  e.state = state;
  e.reason = reason;
  e.max_tracking_error = max_tracking_error_;
  return e;
}

void MotionGenerator::end(TrajectoryEvent::State state, TrajectoryEvent::Reason reason) noexcept {
  if (!running_) return;
  events_.push(event(state, reason));
  running_ = false;
}

Rejection MotionGenerator::start(TrajectoryExecutor& prepared, Clock::time_point now) noexcept {
  const Rejection rej = prepared.begin(setpoint_, limits_);
  if (!rej.ok()) return rej;
  end(TrajectoryEvent::State::kPreempted, TrajectoryEvent::Reason::kReplaced);
  executor_ = &prepared;
  // The setpoint it starts from belongs to the last cycle: time runs from there, so the
  // next cycle continues the motion instead of repeating that setpoint.
  trajectory_start_ = last_cycle_ == Clock::time_point{} ? now : std::min(now, last_cycle_);
  motion_ = Motion::kTrajectory;
  running_ = true;
  max_tracking_error_ = 0;
  events_.push(event(TrajectoryEvent::State::kAccepted, TrajectoryEvent::Reason::kNone));
  events_.push(event(TrajectoryEvent::State::kExecuting, TrajectoryEvent::Reason::kNone));
  return rej;
}

void MotionGenerator::hold() noexcept {
  end(TrajectoryEvent::State::kPreempted, TrajectoryEvent::Reason::kHeld);
  motion_ = Motion::kHold;
}

void MotionGenerator::stop(Clock::time_point now) noexcept {
  end(TrajectoryEvent::State::kPreempted, TrajectoryEvent::Reason::kStopped);
  begin_stop(now, TrajectoryEvent::Reason::kStopped);
}

void MotionGenerator::abort(TrajectoryEvent::Reason reason) noexcept {
  end(TrajectoryEvent::State::kAborted, reason);
  motion_ = Motion::kHold;
}

void MotionGenerator::hold_at(const JointVector& measured) noexcept {
  for (std::size_t j = 0; j < arm_joints_; ++j) {
    setpoint_.position[j] = std::clamp(measured[j], limits_.lower[j], limits_.upper[j]);
    setpoint_.velocity[j] = 0;
    setpoint_.acceleration[j] = 0;
  }
  motion_ = Motion::kHold;
}

void MotionGenerator::hardware_error(std::uint8_t servo_id, Clock::time_point now) noexcept {
  if (running_) {
    hw_event_ = event(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kHardwareError);
    hw_event_.servo_id = servo_id;
    hw_event_pending_ = true;
    hw_event_wait_ = 0;
    running_ = false;
  }
  if (motion_ != Motion::kHold) begin_stop(now, TrajectoryEvent::Reason::kHardwareError);
}

void MotionGenerator::hardware_bits(std::uint8_t servo_id, std::uint8_t bits) noexcept {
  if (!hw_event_pending_ || hw_event_.servo_id != servo_id) return;
  hw_event_.hardware_bits = bits;
  events_.push(hw_event_);
  hw_event_pending_ = false;
}

void MotionGenerator::begin_stop(Clock::time_point now, TrajectoryEvent::Reason reason) noexcept {
  end(TrajectoryEvent::State::kAborted, reason);
  stop_from_ = setpoint_;
  // Braking starts from the last cycle's setpoint, at that cycle's time.
  stop_start_ = last_cycle_ == Clock::time_point{} ? now : std::min(now, last_cycle_);
  motion_ = Motion::kStopping;
}

void MotionGenerator::end_cycle(Clock::time_point now) noexcept {
  if (hw_event_pending_ && ++hw_event_wait_ > kHardwareEventWait) {
    events_.push(hw_event_);  // the error bits could not be read: the abort goes without them
    hw_event_pending_ = false;
  }
  last_cycle_ = now;
}

Setpoint MotionGenerator::sample(Clock::time_point now, const JointVector& measured,
                                 const Fresh& fresh) noexcept {
  if (motion_ != Motion::kHold && motion_ != Motion::kStopping &&
      (!commander_present_ || seconds(now, last_client_) > controller_.watchdog_timeout)) {
    begin_stop(now, TrajectoryEvent::Reason::kWatchdog);
  }
  Setpoint next = setpoint_;
  if (motion_ == Motion::kTrajectory) follow(now, measured, fresh, next);
  if (motion_ == Motion::kStopping) {
    brake_step(now, next);
  } else if (motion_ == Motion::kHold) {
    for (std::size_t j = 0; j < arm_joints_; ++j) {
      next.velocity[j] = 0;
      next.acceleration[j] = 0;
    }
  }
  return next;
}

void MotionGenerator::brake_step(Clock::time_point now, Setpoint& next) noexcept {
  const double elapsed = seconds(now, stop_start_);
  bool resting = true;
  for (std::size_t j = 0; j < arm_joints_; ++j) {
    const SegmentSample s =
        brake(stop_from_.position[j], stop_from_.velocity[j], limits_.acceleration[j], elapsed);
    next.position[j] = s.p;
    next.velocity[j] = s.v;
    next.acceleration[j] = s.a;
    resting = resting && s.v == 0;
  }
  if (resting) motion_ = Motion::kHold;
}

void MotionGenerator::follow(Clock::time_point now, const JointVector& measured, const Fresh& fresh,
                             Setpoint& next) noexcept {
  const TrajectoryExecutor& ex = *executor_;
  const Trajectory& t = ex.trajectory();
  const double elapsed = seconds(now, trajectory_start_);
  ex.sample(elapsed, next);
  const double path_tol = t.path_tolerance > 0 ? t.path_tolerance : controller_.path_tolerance;
  bool broke = false;
  std::size_t broke_joint = 0;
  for (std::size_t j = 0; j < arm_joints_; ++j) {
    if (!t.active[j] || !fresh[j]) continue;
    // Compare with the goal sent last cycle: the servo is tracking that one now.
    const double err = std::abs(setpoint_.position[j] - measured[j]);
    max_tracking_error_ = std::max(max_tracking_error_, err);
    if (err > path_tol && !broke) {
      broke = true;
      broke_joint = j;
    }
  }
  if (broke && running_) {
    TrajectoryEvent e =
        event(TrajectoryEvent::State::kAborted, TrajectoryEvent::Reason::kPathTolerance);
    e.joint = broke_joint;
    events_.push(e);
    running_ = false;
    begin_stop(now, TrajectoryEvent::Reason::kPathTolerance);
  } else if (elapsed >= ex.duration()) {
    finish_if_at_goal(elapsed, measured);
  }
}

void MotionGenerator::finish_if_at_goal(double elapsed, const JointVector& measured) noexcept {
  const TrajectoryExecutor& ex = *executor_;
  const Trajectory& t = ex.trajectory();
  const double goal_tol = t.goal_tolerance > 0 ? t.goal_tolerance : controller_.goal_tolerance;
  const double goal_time =
      t.goal_time_tolerance > 0 ? t.goal_time_tolerance : controller_.goal_time_tolerance;
  double worst = 0;
  for (std::size_t j = 0; j < arm_joints_; ++j) {
    if (t.active[j])
      worst = std::max(worst, std::abs(t.points[t.size - 1].position[j] - measured[j]));
  }
  if (worst > goal_tol && elapsed <= ex.duration() + goal_time) return;
  const bool ok = worst <= goal_tol;
  TrajectoryEvent e =
      event(ok ? TrajectoryEvent::State::kSucceeded : TrajectoryEvent::State::kAborted,
            ok ? TrajectoryEvent::Reason::kNone : TrajectoryEvent::Reason::kGoalTolerance);
  e.final_error = worst;
  if (running_) events_.push(e);
  running_ = false;
  motion_ = Motion::kHold;
}

}  // namespace armlab::controller
