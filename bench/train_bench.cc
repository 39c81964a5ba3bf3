// Training speed of the learned strategies: gradient updates per second on synthetic replay
// (the networks alone) and training episodes per second on hall (simulator + coordinator +
// updates, what `vorex train --world hall` does); vrptr's training episodes and its decision
// time for 2, 16 and 64 robots. One torch thread unless VOREX_TORCH_THREADS.

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <random>

#include "cli/training_env.h"
#include "core/costmap.h"
#include "policy/learned/learned_strategies.h"
#include "policy/learned/pointer_trainer.h"
#include "policy/learned/trainer.h"
#include "sim/world.h"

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

// One whole vrptr training episode on hall acted by its policy (2 robots, at most 60 rounds),
// with its privileged view and its 4 gradient updates, after a warm-up of 4 episodes.
void BM_PointerTrainingEpisodeHall(benchmark::State& state) {
  SetThreads();
  PointerConfig c;
  c.teacher_episodes = 0;
  c.warmup_episodes = 1;
  PointerTrainer trainer(c);
  TrainingWorlds worlds({"hall"}, 1);
  TrainPointerEpisodes(trainer, worlds, 2, 60, 4, 1);
  int64_t episodes = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(TrainPointerEpisodes(trainer, worlds, 2, 60, 1, 1));
    ++episodes;
  }
  state.counters["episodes/s"] =
      benchmark::Counter(static_cast<double>(episodes), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PointerTrainingEpisodeHall)->Unit(benchmark::kMillisecond)->Iterations(10);

// One vrptr decision round (every robot asks) for N robots in the hall: the truth known within
// 6 m of each robot, unknown beyond, robots at random free places 0.6 m apart (seeded). The
// second argument is the joint search's proposals per robot: kServedSearchProposals is what
// vorexd serves as `vrptr` (fleets of up to kMaxSearchRobots), 0 the network's argmax alone.
void BM_PointerDecision(benchmark::State& state) {
  SetThreads();
  const int robots = static_cast<int>(state.range(0));
  const int search = static_cast<int>(state.range(1));
  const World world = MakeWorld("hall");
  const GridGeometry& g = world.geometry();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(g.origin().x, g.max_corner().x);
  std::uniform_real_distribution<double> uy(g.origin().y, g.max_corner().y);
  std::vector<RobotView> views;
  for (int attempt = 0; attempt < 1000000 && static_cast<int>(views.size()) < robots; ++attempt) {
    const Point2 p{ux(rng), uy(rng)};
    if (!world.IsFreeDisc(p, 0.3)) continue;
    bool apart = true;
    for (const RobotView& v : views) apart = apart && Distance(v.pose.position(), p) >= 0.6;
    if (!apart) continue;
    RobotView v;
    v.id = static_cast<RobotId>(views.size());
    v.pose = {p.x, p.y, 0.0};
    v.needs_goal = true;
    views.push_back(v);
  }
  OccupancyGrid map(g, kUnknown);
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      const Point2 c = g.CenterOf({x, y});
      for (const RobotView& v : views) {
        if (Distance(c, v.pose.position()) < 6.0) {
          map.Set({x, y}, world.truth().At({x, y}));
          break;
        }
      }
    }
  }
  const Costmap costmap = InflateObstacles(map, InflationParams{});
  const DecisionContext context{map, costmap, views, 1, 0.0};
  const auto strategy = LoadPointerStrategy(ShippedPolicyPath("vrptr"), search);
  for (auto _ : state) {
    strategy->Reset(1);
    benchmark::DoNotOptimize(strategy->Decide(context, Deadline::Never()));
  }
  state.counters["robots"] = robots;
  state.counters["search"] = search;
}
BENCHMARK(BM_PointerDecision)
    ->Args({2, 0})
    ->Args({2, kServedSearchProposals})
    ->Args({8, kServedSearchProposals})
    ->Args({16, 0})
    ->Args({64, 0})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vorex
