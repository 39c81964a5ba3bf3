// Training speed of the learned strategies: gradient updates per second on synthetic replay
// (the networks alone) and training episodes per second on hall (simulator + coordinator +
// updates, what `vorex train --world hall` does). One torch thread unless VOREX_TORCH_THREADS.

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <random>

#include "cli/training_env.h"
#include "policy/learned/learned_strategies.h"
#include "policy/learned/trainer.h"

namespace vorex {
namespace {

void SetThreads() {
  const char* env = std::getenv("VOREX_TORCH_THREADS");
  SetTorchThreads(env != nullptr ? std::atoi(env) : 1);
}

EpisodeData RandomEpisode(const LearnerConfig& c, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  EpisodeData e;
  e.steps = c.max_steps;
  e.robots = c.robots;
  e.obs_size = ObservationSize(c.observation);
  e.obs.resize(static_cast<size_t>(e.steps) * e.robots * e.obs_size);
  e.actions.resize(static_cast<size_t>(e.steps) * e.robots * 2);
  e.rewards.resize(static_cast<size_t>(e.steps) * e.robots);
  for (float& x : e.obs) x = u(rng);
  for (float& x : e.actions) x = u(rng);
  for (float& x : e.rewards) x = u(rng);
  return e;
}

// One MATD3 gradient update (table 1 defaults: 64 transitions = 4 sequences of 20 steps, 2
// robots, hidden 256), or one PPO epoch over an 8-episode rollout.
void BM_GradientUpdate(benchmark::State& state, Algo algo) {
  SetThreads();
  LearnerConfig c;
  c.algo = algo;
  Trainer trainer(c);
  for (int k = 0; k < 64; ++k) trainer.AddEpisode(RandomEpisode(c, k));
  int64_t updates = 0;
  for (auto _ : state) {
    if (algo == Algo::kMappo) {
      state.PauseTiming();
      for (int k = 0; k < c.ppo_rollout_episodes; ++k) trainer.AddEpisode(RandomEpisode(c, k));
      state.ResumeTiming();
    }
    updates += trainer.Update(1).updates;
  }
  state.counters["updates/s"] =
      benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_GradientUpdate, vrmatd3, Algo::kVrMatd3)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GradientUpdate, matd3, Algo::kMatd3)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GradientUpdate, mappo, Algo::kMappo)->Unit(benchmark::kMillisecond);

// One whole training episode of vrmatd3 on hall (20 steps, 2 robots, then its 10 updates),
// after a replay warm-up, as in `vorex train --world hall`.
void BM_TrainingEpisodeHall(benchmark::State& state) {
  SetThreads();
  LearnerConfig c;
  Trainer trainer(c);
  for (int k = 0; k < c.warmup_episodes; ++k) trainer.AddEpisode(RandomEpisode(c, k));
  TrainingWorlds worlds({"hall"}, 1);
  int64_t episodes = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(TrainOneEpisode(trainer, worlds));
    ++episodes;
  }
  state.counters["episodes/s"] =
      benchmark::Counter(static_cast<double>(episodes), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TrainingEpisodeHall)->Unit(benchmark::kMillisecond)->Iterations(20);

}  // namespace
}  // namespace vorex
