// SPDX-License-Identifier: Apache-2.0
// Cost of the fusion library's per-message and per-control-tick calls.
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Cholesky>

#include "fusion/clock_sync.h"
#include "fusion/extrinsics.h"
#include "fusion/pose_filter.h"

namespace edgetrack {
namespace {

constexpr int64_t kPeriodUs = 10'000;  // two cameras at 50 Hz, interleaved
constexpr int kCount = 4096;

// Noisy world-frame measurements of a target at rest, 1 mm and 2 mrad, at kPeriodUs.
std::vector<WorldMeasurement> measurements() {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0, 1);
  Matrix6d c = Matrix6d::Zero();
  c.diagonal() << 1e-6, 1e-6, 1e-6, 4e-6, 4e-6, 4e-6;
  std::vector<WorldMeasurement> out(kCount);
  for (int i = 0; i < kCount; ++i) {
    WorldMeasurement& m = out[static_cast<std::size_t>(i)];
    m.exposureUtime = int64_t{i} * kPeriodUs;
    m.pose.positionM = Eigen::Vector3d(0.1 + 1e-3 * n(rng), 1e-3 * n(rng), 1e-3 * n(rng));
    m.pose.orientation = quaternionFromRotationVector(
        Eigen::Vector3d(0.3 + 2e-3 * n(rng), 2e-3 * n(rng), 2e-3 * n(rng)));
    m.covariance = c;
  }
  return out;
}

// The measurement for the i-th call: the sequence repeated, each pass later than the last.
WorldMeasurement at(const std::vector<WorldMeasurement>& ms, int64_t i) {
  WorldMeasurement m = ms[static_cast<std::size_t>(i % kCount)];
  m.exposureUtime = i * kPeriodUs;
  return m;
}

void BM_PoseFilterUpdate(benchmark::State& state) {
  const auto ms = measurements();
  PoseFilter dut;
  int64_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(dut.addMeasurement(at(ms, i++)));
  state.counters["rejected"] = static_cast<double>(dut.rejectedCount());
}

// Six measurements, in order or with the first arriving after the other five (a re-run of six).
void BM_PoseFilterSixInOrder(benchmark::State& state) {
  const auto ms = measurements();
  PoseFilter dut;
  int64_t i = 0;
  for (auto _ : state) {
    for (int k = 0; k < 6; ++k) benchmark::DoNotOptimize(dut.addMeasurement(at(ms, i + k)));
    i += 6;
  }
}

void BM_PoseFilterSixOneLate(benchmark::State& state) {
  const auto ms = measurements();
  PoseFilter dut;
  int64_t i = 0;
  for (auto _ : state) {
    for (int k = 1; k < 6; ++k) benchmark::DoNotOptimize(dut.addMeasurement(at(ms, i + k)));
    benchmark::DoNotOptimize(dut.addMeasurement(at(ms, i)));
    i += 6;
  }
  state.counters["out_of_sequence"] = static_cast<double>(dut.outOfSequenceCount());
}

void BM_PoseFilterPredict(benchmark::State& state) {
  const auto ms = measurements();
  PoseFilter dut;
  for (int64_t i = 0; i < 200; ++i) dut.addMeasurement(at(ms, i));
  const int64_t t0 = dut.state().timeUtime;
  int64_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(dut.predict(t0 + (k++ % 40) * 1000));
}

void BM_ToWorld(benchmark::State& state) {
  Extrinsics e;
  e.worldFromCamera.positionM = Eigen::Vector3d(-1, 0, 0.5);
  e.worldFromCamera.orientation = quaternionFromRotationVector(Eigen::Vector3d(0.1, 1.5, 0));
  e.covariance = 1e-6 * Matrix6d::Identity();
  const auto ms = measurements();
  std::size_t i = 0;
  for (auto _ : state) {
    const WorldMeasurement& m = ms[i++ % ms.size()];
    benchmark::DoNotOptimize(toWorld(e, m.pose, m.covariance));
  }
}

// One message into a full window (the estimate is refitted on every sample).
void BM_ClockSyncAddSample(benchmark::State& state) {
  ClockSyncOptions o;
  o.windowSamples = static_cast<int>(state.range(0));
  ClockSync dut(o);
  std::mt19937_64 rng(2);
  std::exponential_distribution<double> delay(1.0 / 1500);
  std::vector<int64_t> delays(kCount);
  for (auto& d : delays) d = static_cast<int64_t>(delay(rng));
  int64_t host = 1'000'000'000;
  auto next = [&](std::size_t k) {
    host += o.mergeSpacingUs;  // one slot per sample: the worst case
    return ClockSample{host, host + 1'700'000'000'000'000,
                       host + 50'000 + delays[k % delays.size()]};
  };
  std::size_t k = 0;
  for (int j = 0; j < o.windowSamples; ++j) dut.addSample(next(k++));
  for (auto _ : state) benchmark::DoNotOptimize(dut.addSample(next(k++)));
}

BENCHMARK(BM_PoseFilterUpdate);
BENCHMARK(BM_PoseFilterSixInOrder);
BENCHMARK(BM_PoseFilterSixOneLate);
BENCHMARK(BM_PoseFilterPredict);
BENCHMARK(BM_ToWorld);
BENCHMARK(BM_ClockSyncAddSample)->Arg(128)->Arg(512);

}  // namespace
}  // namespace edgetrack

BENCHMARK_MAIN();
