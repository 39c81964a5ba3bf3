// `vorex train --algo walls`: the wall predictor of the round search (policy/wall_prediction.h,
// policy/learned/wall_model.h), trained on merged maps met in simulated episodes.
//
// Data: episodes of `joint` (even episodes) and `utility` (odd ones) on the training worlds,
// `--jobs` at once; at every decision, crops of 64 x 64 coarse cells centred on band cells of
// the merged map, labelled with the world's ground truth. Every tenth episode's crops are held
// out. Then `--epochs` passes of Adam over the rest; the held-out loss, precision and recall at
// 0.5 are printed after each pass.

#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>

#include "cli/commands.h"
#include "cli/training_env.h"
#include "policy/learned/learned_strategies.h"
#include "policy/learned/wall_model.h"

namespace vorex {
namespace {

constexpr int kCrop = 64;
constexpr int kCropsPerDecision = 3;

// Passes every decision's merged map to the sample store, then decides as "inner".
class RecordingStrategy final : public Strategy {
 public:
  RecordingStrategy(std::unique_ptr<Strategy> inner, const OccupancyGrid& truth,
                    const WallModelConfig& config, uint64_t seed, std::vector<WallSample>& out)
      : inner_(std::move(inner)), truth_(truth), config_(config), rng_(seed), out_(out) {}
  std::string_view Name() const override { return inner_->Name(); }
  void Reset(uint64_t seed) override { inner_->Reset(seed); }
  std::vector<DecisionRecord> Decide(const DecisionContext& context, Deadline deadline) override {
    const CoarseMap view(context.map, config_.band_cells, config_.margin_cells);
    if (!view.empty() && view.band_count() > 0) {
      AppendWallCrops(view, view.Labels(truth_), kCrop, kCropsPerDecision, rng_, out_);
    }
    return inner_->Decide(context, deadline);
  }
  void OnOutcome(RobotId robot, Point2 target, GoalStatus status) override {
    inner_->OnOutcome(robot, target, status);
  }

 private:
  std::unique_ptr<Strategy> inner_;
  const OccupancyGrid& truth_;
  WallModelConfig config_;
  std::mt19937_64 rng_;
  std::vector<WallSample>& out_;
};

}  // namespace

int RunWallTrain(const TrainOptions& o) {
  SetTorchThreads(o.threads);
  const std::string out = o.out.empty() ? "walls.pt" : o.out;
  std::unique_ptr<TrainingWorlds> worlds;
  try {
    worlds = std::make_unique<TrainingWorlds>(SplitCommaList(o.world), o.seed);
  } catch (const std::exception& e) {
    throw UsageError(std::string("--world: ") + e.what());
  }
  WallModelConfig config;
  config.seed = o.seed;
  const int max_steps = o.max_steps > 0 ? o.max_steps : 60;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  // The episodes, "jobs" at a time; each worker keeps its own crops, merged in episode order
  // afterwards, so the data does not depend on the threads' timing.
  std::vector<std::vector<WallSample>> per_episode(o.episodes);
  std::vector<std::string> world_names(o.episodes);
  std::mutex mutex;  // TrainingWorlds' cache and the progress line
  int next = 0, done = 0;
  auto worker = [&] {
    for (;;) {
      int e = 0;
      const World* world = nullptr;
      {
        const std::lock_guard lock(mutex);
        if (next >= o.episodes) return;
        e = next++;
        world = &worlds->For(e);
      }
      const uint64_t seed = TrainingEpisodeSeed(o.seed, e);
      EpisodeConfig episode;
      episode.robots = o.robots;
      episode.seed = seed;
      episode.max_steps = max_steps;
      episode.target_coverage = 0.9;
      episode.schedule = Schedule::kSync;
      auto strategy =
          std::make_unique<RecordingStrategy>(MakeStrategy(e % 2 == 0 ? "joint" : "utility"),
                                              world->truth(), config, seed, per_episode[e]);
      RunWithStrategy(*world, episode, std::move(strategy));
      const std::lock_guard lock(mutex);
      world_names[e] = world->name();
      ++done;
      if (!o.quiet) {
        std::fprintf(stderr, "\rcollecting: episode %d/%d  %.0f s ", done, o.episodes, elapsed());
        std::fflush(stderr);
      }
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < std::max(1, o.jobs); ++j) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  std::vector<WallSample> train, held_out;
  for (int e = 0; e < o.episodes; ++e) {
    std::vector<WallSample>& to = e % 10 == 9 ? held_out : train;
    for (WallSample& s : per_episode[e]) to.push_back(std::move(s));
  }
  if (!o.quiet) std::fprintf(stderr, "\n");
  std::printf(
      "collected %zu training and %zu held-out crops of %d x %d cells from %d episodes in "
      "%.1f s\n",
      train.size(), held_out.size(), kCrop, kCrop, o.episodes, elapsed());
  if (train.empty()) throw UsageError("no training crops: the episodes met no band cell");

  // --resume starts from a trained model (fine-tuning; its "before" line scores it on the
  // held-out crops of these worlds); otherwise from fresh weights.
  std::unique_ptr<WallModel> resumed;
  if (!o.resume.empty()) {
    try {
      resumed = WallModel::Load(o.resume);
    } catch (const std::exception& e) {
      throw UsageError(std::string("--resume: ") + e.what());
    }
  }
  std::unique_ptr<WallModel> fresh = resumed ? nullptr : std::make_unique<WallModel>(config);
  WallModel& model = resumed ? *resumed : *fresh;
  std::mt19937_64 rng(o.seed);
  const WallScores before = model.Score(held_out, 0.5);
  std::printf("before: held-out loss %.4f, at 0.5 precision %.3f recall %.3f\n", before.loss,
              before.precision(), before.recall());
  for (int epoch = 1; epoch <= o.epochs; ++epoch) {
    const double lr = epoch <= (o.epochs * 2 + 2) / 3 ? 2e-3 : 5e-4;
    const double loss = model.TrainEpoch(train, 16, lr, rng);
    const WallScores s = model.Score(held_out, 0.5);
    std::printf(
        "epoch %d/%d: training loss %.4f, held-out loss %.4f, walls %.1f %% of %lld band cells, "
        "at 0.5 precision %.3f recall %.3f  (%.0f s)\n",
        epoch, o.epochs, loss, s.loss, s.cells > 0 ? 100.0 * s.walls / s.cells : 0.0,
        static_cast<long long>(s.cells), s.precision(), s.recall(), elapsed());
    std::fflush(stdout);
    model.Save(out);
  }
  for (const double t : {0.3, 0.5, 0.7, 0.9}) {
    const WallScores s = model.Score(held_out, t);
    std::printf("held out at %.1f: precision %.3f recall %.3f\n", t, s.precision(), s.recall());
  }
  model.Save(out);
  std::printf("trained the wall predictor on %d episodes in %.1f s: %s\n", o.episodes, elapsed(),
              out.c_str());
  return 0;
}

}  // namespace vorex
