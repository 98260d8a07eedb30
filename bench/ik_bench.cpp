// Analytic inverse kinematics (armlab::host::InverseKinematics) against a numeric baseline
// written here: damped least squares on the same 5-DoF task (tool point, pitch, roll as
// ik.hpp defines them), Jacobian by forward differences, lambda 0.01, iterated until the
// position is within 1e-6 m and both angles within 1e-6 rad (at most 100 iterations).
//
// Targets: a fixed seeded set, FK of random configurations inside the limits with the tool
// point above the board. The DLS solver starts from `current`: warm = the target's own
// configuration with 0.3 rad of noise per joint (tracking a nearby pose), cold = the sleep
// pose. The analytic solver gets the same `current` (it only ranks by it).
//
// Google Benchmark reports the mean time per solve; after the runs, a plain timing pass
// prints median / p90 / p99 per solve and the ratios DLS / analytic.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "armlab/common/arm_config.hpp"
#include "armlab/common/error.hpp"
#include "armlab/common/kinematics.hpp"
#include "armlab/host/motion/ik.hpp"

#ifndef ARMLAB_SOURCE_DIR
#define ARMLAB_SOURCE_DIR "."
#endif

namespace {

using armlab::kPi;
using armlab::host::IkTarget;
using armlab::kin::JointAngles;
using armlab::kin::kArmJoints;
using Vector5 = Eigen::Matrix<double, 5, 1>;
using Matrix5 = Eigen::Matrix<double, 5, 5>;

constexpr std::size_t kTargets = 2000;
constexpr unsigned kSeed = 550;

double wrap(double a) {
  double w = std::remainder(a, 2 * kPi);
  if (w <= -kPi) w += 2 * kPi;
  return w;
}

const armlab::ArmConfig& config() {
  static const armlab::ArmConfig c =
      armlab::load_arm_config(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  return c;
}

// Tool point, pitch and roll of a pose about the azimuth alpha (ik.hpp's definitions).
Vector5 task_of(const Eigen::Isometry3d& pose, double alpha) {
  const Eigen::Matrix3d& r = pose.linear();
  const Eigen::Vector3d x = r.col(0);
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  const double pitch = std::atan2(-x.z(), x.x() * ca + x.y() * sa);
  const Eigen::Matrix3d ref = (Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
                                  .toRotationMatrix();
  const Eigen::Matrix3d m = ref.transpose() * r;
  const double roll = wrap(alpha + kPi / 2 - std::atan2(m(2, 1), m(1, 1)));
  Vector5 v;
  v << pose.translation(), pitch, roll;
  return v;
}

Vector5 difference(const Vector5& a, const Vector5& b) {
  Vector5 d = a - b;
  d(3) = wrap(d(3));
  d(4) = wrap(d(4));
  return d;
}

struct DlsResult {
  JointAngles q{};
  int iterations = 0;
  bool converged = false;
};

class DlsIk {
 public:
  static constexpr double kLambda = 0.01;
  static constexpr double kTolerance = 1e-6;  // [m] and [rad]
  static constexpr double kStep = 1e-7;       // [rad] finite difference
  static constexpr int kMaxIterations = 100;

  explicit DlsIk(const armlab::ArmConfig& c) : fk_(c) {
    for (std::size_t j = 0; j < kArmJoints; ++j) {
      lower_[j] = c.joints[j].lower;
      upper_[j] = c.joints[j].upper;
    }
  }

  [[nodiscard]] DlsResult solve(const IkTarget& t, const JointAngles& start) const {
    const double alpha = std::atan2(t.position.y(), t.position.x());
    Vector5 goal;
    goal << t.position, t.pitch, t.roll;
    DlsResult out;
    out.q = start;
    Vector5 f = task_of(fk_.fk(out.q), alpha);
    for (; out.iterations < kMaxIterations; ++out.iterations) {
      const Vector5 e = difference(goal, f);
      if (e.head<3>().norm() < kTolerance && std::abs(e(3)) < kTolerance &&
          std::abs(e(4)) < kTolerance) {
        out.converged = true;
        return out;
      }
      Matrix5 jac;
      for (std::size_t j = 0; j < kArmJoints; ++j) {
        JointAngles qh = out.q;
        qh[j] += kStep;
        jac.col(static_cast<Eigen::Index>(j)) = difference(task_of(fk_.fk(qh), alpha), f) / kStep;
      }
      const Matrix5 damped = jac * jac.transpose() + kLambda * kLambda * Matrix5::Identity();
      const Vector5 dq = jac.transpose() * damped.ldlt().solve(e);
      for (std::size_t j = 0; j < kArmJoints; ++j) {
        out.q[j] = std::clamp(out.q[j] + dq(static_cast<Eigen::Index>(j)), lower_[j], upper_[j]);
      }
      f = task_of(fk_.fk(out.q), alpha);
    }
    const Vector5 e = difference(goal, f);
    out.converged = e.head<3>().norm() < kTolerance && std::abs(e(3)) < kTolerance &&
                    std::abs(e(4)) < kTolerance;
    return out;
  }

 private:
  armlab::kin::ArmKinematics fk_;
  JointAngles lower_{}, upper_{};
};

struct Case {
  IkTarget target;
  JointAngles warm;  // near the target's configuration
};

const std::vector<Case>& cases() {
  static const std::vector<Case> set = [] {
    const armlab::kin::ArmKinematics fk(config());
    std::mt19937 rng(kSeed);
    std::normal_distribution<double> noise(0.0, 0.3);
    std::vector<Case> out;
    out.reserve(kTargets);
    while (out.size() < kTargets) {
      JointAngles q{};
      for (std::size_t j = 0; j < kArmJoints; ++j) {
        std::uniform_real_distribution<double> u(config().joints[j].lower,
                                                 config().joints[j].upper);
        q[j] = u(rng);
      }
      const Eigen::Isometry3d pose = fk.fk(q);
      if (pose.translation().z() < 0) continue;
      const Eigen::Vector3d p = pose.translation();
      const Vector5 task = task_of(pose, std::atan2(p.y(), p.x()));
      Case c;
      c.target = {p, task(3), task(4)};
      for (std::size_t j = 0; j < kArmJoints; ++j) {
        c.warm[j] =
            std::clamp(q[j] + noise(rng), config().joints[j].lower, config().joints[j].upper);
      }
      out.push_back(c);
    }
    return out;
  }();
  return set;
}

const JointAngles kSleep{0.0, -1.80, 1.55, 0.8, 0.0};

void BM_AnalyticIk(benchmark::State& state) {
  const armlab::host::InverseKinematics ik(config());
  const auto& set = cases();
  std::size_t i = 0;
  double solutions = 0;
  for (auto _ : state) {
    const Case& c = set[i];
    i = (i + 1) % set.size();
    auto result = ik.solve(c.target, c.warm);
    solutions += static_cast<double>(result.solutions.size());
    benchmark::DoNotOptimize(result);
  }
  state.counters["solutions"] = benchmark::Counter(solutions, benchmark::Counter::kAvgIterations);
}

void dls(benchmark::State& state, bool warm) {
  const DlsIk ik(config());
  const auto& set = cases();
  std::size_t i = 0;
  double iterations = 0, converged = 0;
  for (auto _ : state) {
    const Case& c = set[i];
    i = (i + 1) % set.size();
    DlsResult result = ik.solve(c.target, warm ? c.warm : kSleep);
    iterations += result.iterations;
    converged += result.converged ? 1 : 0;
    benchmark::DoNotOptimize(result);
  }
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["converged"] = benchmark::Counter(converged, benchmark::Counter::kAvgIterations);
}
void BM_DlsIkWarm(benchmark::State& state) {
  dls(state, true);
}
void BM_DlsIkCold(benchmark::State& state) {
  dls(state, false);
}

BENCHMARK(BM_AnalyticIk)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DlsIkWarm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DlsIkCold)->Unit(benchmark::kMicrosecond);

// Console output as usual, and the mean real time of each benchmark kept for the ratio.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.run_type == Run::RT_Iteration && !r.error_occurred) {
        mean_us_[r.run_name.function_name] =
            r.GetAdjustedRealTime() * benchmark::GetTimeUnitMultiplier(benchmark::kMicrosecond) /
            benchmark::GetTimeUnitMultiplier(r.time_unit);
      }
    }
  }
  [[nodiscard]] const std::map<std::string, double>& mean_us() const { return mean_us_; }

 private:
  std::map<std::string, double> mean_us_;
};

struct Percentiles {
  double median = 0, p90 = 0, p99 = 0, mean = 0;  // [us]
};

Percentiles percentiles(std::vector<double> us) {
  if (us.empty()) return {};
  std::sort(us.begin(), us.end());
  const auto at = [&](double f) {
    return us[static_cast<std::size_t>(f * static_cast<double>(us.size() - 1))];
  };
  double sum = 0;
  for (const double v : us) sum += v;
  return {at(0.5), at(0.9), at(0.99), sum / static_cast<double>(us.size())};
}

struct Timings {
  Percentiles all, converged;
  double converged_share = 0;
};

// `solve` returns whether it succeeded (converged); each call is timed on its own.
template <typename Solve>
Timings time_each(Solve&& solve) {
  using Clock = std::chrono::steady_clock;
  std::vector<double> all, ok;
  const auto& set = cases();
  for (int rep = 0; rep < 3; ++rep) {
    for (const Case& c : set) {
      const auto t0 = Clock::now();
      const bool good = solve(c);
      const auto t1 = Clock::now();
      const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
      all.push_back(us);
      if (good) ok.push_back(us);
    }
  }
  const double share = static_cast<double>(ok.size()) / static_cast<double>(all.size());
  return {percentiles(std::move(all)), percentiles(std::move(ok)), share};
}

void print_percentiles() {
  const armlab::host::InverseKinematics analytic(config());
  const DlsIk numeric(config());
  const Timings a = time_each([&](const Case& c) {
    try {
      auto r = analytic.solve(c.target, c.warm);
      benchmark::DoNotOptimize(r);
      return true;
    } catch (const armlab::Error&) {
      return false;
    }
  });
  const auto dls_from = [&](bool warm) {
    return [&numeric, warm](const Case& c) {
      DlsResult r = numeric.solve(c.target, warm ? c.warm : kSleep);
      benchmark::DoNotOptimize(r);
      return r.converged;
    };
  };
  const Timings w = time_each(dls_from(true));
  const Timings k = time_each(dls_from(false));
  std::printf("\nPer solve over %zu targets x 3 (steady_clock around each call) [us]:\n",
              cases().size());
  std::printf("  %-26s %9s %9s %9s %9s %10s\n", "solver", "median", "p90", "p99", "mean", "solved");
  const auto row = [](const char* name, const Percentiles& p, double share) {
    std::printf("  %-26s %9.3f %9.3f %9.3f %9.3f %9.1f%%\n", name, p.median, p.p90, p.p99, p.mean,
                100.0 * share);
  };
  row("analytic", a.all, a.converged_share);
  row("DLS warm start", w.all, w.converged_share);
  row("DLS warm, converged only", w.converged, 1.0);
  row("DLS cold start (sleep)", k.all, k.converged_share);
  row("DLS cold, converged only", k.converged, 1.0);
  std::printf(
      "  ratio DLS / analytic, median: warm %.1fx (converged only %.1fx), cold %.1fx "
      "(converged only %.1fx)\n",
      w.all.median / a.all.median, w.converged.median / a.all.median, k.all.median / a.all.median,
      k.converged.median / a.all.median);
  std::printf("  ratio DLS / analytic, mean:   warm %.1fx, cold %.1fx\n", w.all.mean / a.all.mean,
              k.all.mean / a.all.mean);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  (void)cases();  // built before any timing
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const auto& mean = reporter.mean_us();
  const auto analytic = mean.find("BM_AnalyticIk");
  if (analytic != mean.end()) {
    for (const char* name : {"BM_DlsIkWarm", "BM_DlsIkCold"}) {
      const auto it = mean.find(name);
      if (it == mean.end()) continue;
      std::printf("ratio %s / BM_AnalyticIk (mean time per solve): %.1fx (%.3f us vs %.3f us)\n",
                  name, it->second / analytic->second, it->second, analytic->second);
    }
  }
  print_percentiles();
  benchmark::Shutdown();
  return 0;
}
