// `vorex train`: trains a learned strategy in the in-process simulator.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli/commands.h"
#include "cli/training_env.h"
#include "policy/learned/learned_strategies.h"
#include "storage/run_store.h"

namespace vorex {
namespace {

std::string WithExtension(const std::string& path, const std::string& extension) {
  return std::filesystem::path(path).replace_extension(extension).string();
}

void DrawBar(int done, int total, double reward_avg, double coverage_avg, double eps, bool final) {
  constexpr int kWidth = 24;
  const int filled = total > 0 ? std::min(kWidth, done * kWidth / total) : kWidth;
  const double eta = eps > 0 ? (total - done) / eps : 0.0;
  std::fprintf(stderr,
               "\r[%.*s%*s] episode %d/%d  reward(avg20) %7.2f  coverage(avg20) %5.1f%%  "
               "%.2f ep/s  eta %.0f s ",
               filled, "########################", kWidth - filled, "", done, total, reward_avg,
               100.0 * coverage_avg, eps, eta);
  if (final) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

// The means of the last 20 episodes' return and coverage, for the progress bar.
class RecentMeans {
 public:
  void Add(double reward, double coverage) {
    rewards_.push_back(reward);
    coverages_.push_back(coverage);
    if (rewards_.size() > 20) {
      rewards_.pop_front();
      coverages_.pop_front();
    }
  }
  double reward() const { return Mean(rewards_); }
  double coverage() const { return Mean(coverages_); }

 private:
  static double Mean(const std::deque<double>& v) {
    double sum = 0.0;
    for (double x : v) sum += x;
    return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
  }
  std::deque<double> rewards_, coverages_;
};

// Where a training run writes: the full checkpoint, the actor and the curve.
struct TrainPaths {
  std::string out, actor_out, csv;
};
TrainPaths PathsOf(const TrainOptions& o) {
  TrainPaths p;
  p.out = o.out.empty() ? o.algo + ".ckpt" : o.out;
  p.actor_out = o.actor_out.empty() ? WithExtension(p.out, ".pt") : o.actor_out;
  p.csv = o.csv.empty() ? WithExtension(p.out, ".csv") : o.csv;
  if (p.actor_out == p.out) throw UsageError("--actor-out: must differ from --out");
  return p;
}

}  // namespace

void AddTrainOptions(CLI::App& app, TrainOptions& o) {
  app.add_option("--algo", o.algo,
                 "vrptr, vrmatd3, rmatd3, matd3, mappo, or walls (the wall predictor of the "
                 "round search: --out is the model, default walls.pt)")
      ->check(CLI::IsMember({"vrptr", "vrmatd3", "rmatd3", "matd3", "mappo", "walls"}))
      ->capture_default_str();
  app.add_option("--world", o.world,
                 "Comma-separated training worlds, used in turn: corridor, hall, office, "
                 "random:SEED, YAML maps, \"random\" (a new procedural world each time) or "
                 "\"mix\" (corridor,hall,office,random)")
      ->capture_default_str();
  app.add_option("--episodes", o.episodes, "Total training episodes (a resumed run counts on)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--seed", o.seed, "Seed of the networks, the noise and the episodes")
      ->capture_default_str();
  app.add_option("--out", o.out,
                 "Full training checkpoint (networks, optimisers, replay) [default: ALGO.ckpt]");
  app.add_option("--actor-out", o.actor_out,
                 "Actor-only checkpoint, what `--policy` and policies/ use [default: --out "
                 "with .pt]");
  app.add_option("--resume", o.resume,
                 "Continue from this full training checkpoint (walls: start from this model)");
  app.add_option("--csv", o.csv, "Training curve, one row per episode [default: --out with .csv]");
  app.add_option("--db", o.db, "Also store the final checkpoint in this SQLite file");
  app.add_option("--threads", o.threads, "Torch intra-op threads (1: deterministic)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--robots", o.robots, "Robots per episode")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  app.add_option("--max-steps", o.max_steps,
                 "RL steps (decision rounds) per episode [default: 20, the paper's; vrptr 60]")
      ->check(CLI::Range(1, 1000));
  app.add_option("--jobs", o.jobs, "vrptr: episodes acted at once, one thread each")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  app.add_option("--updates-per-episode", o.updates_per_episode,
                 "MATD3 gradient updates after each episode")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  app.add_option("--save-every", o.save_every, "Write the checkpoints every this many episodes")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--epochs", o.epochs, "walls: passes over the collected crops")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_flag("-q,--quiet", o.quiet, "No progress bar");
}

namespace {

std::string_view ActingName(PointerActing acting) {
  switch (acting) {
    case PointerActing::kPolicy:
      return "policy";
    case PointerActing::kUtilityTeacher:
      return "utility";
    case PointerActing::kVoronoiTeacher:
      return "voronoi";
  }
  return "policy";
}

// `vorex train --algo vrptr`: teachers first, then the policy itself, `--jobs` episodes at once.
int RunPointerTrain(const TrainOptions& o) {
  SetTorchThreads(o.threads);
  const TrainPaths paths = PathsOf(o);
  const std::string &out = paths.out, &actor_out = paths.actor_out, &csv_path = paths.csv;
  std::unique_ptr<PointerTrainer> trainer;
  if (!o.resume.empty()) {
    try {
      trainer = PointerTrainer::Load(o.resume);
    } catch (const std::runtime_error& e) {
      throw UsageError(std::string("--resume: ") + e.what());
    }
  } else {
    PointerConfig config;
    config.seed = o.seed;
    trainer = std::make_unique<PointerTrainer>(config);
  }
  std::unique_ptr<TrainingWorlds> worlds;
  try {
    worlds = std::make_unique<TrainingWorlds>(SplitCommaList(o.world), trainer->config().seed);
  } catch (const std::exception& e) {
    throw UsageError(std::string("--world: ") + e.what());
  }
  const int max_steps = o.max_steps > 0 ? o.max_steps : 60;
  const bool append = !o.resume.empty() && std::filesystem::exists(csv_path);
  std::ofstream csv(csv_path, append ? std::ios::app : std::ios::trunc);
  if (!csv) throw UsageError("--csv: cannot write " + csv_path);
  if (!append) {
    csv << "episode,world,seed,acting,steps,time_s,coverage,success,end,reward,decisions,"
           "critic_loss,actor_loss,updates,wall_s\n";
  }
  RecentMeans recent;
  const auto start = std::chrono::steady_clock::now();
  const int first = trainer->episodes();
  int next_save = (first / o.save_every + 1) * o.save_every;
  auto save = [&] {
    trainer->Save(out);
    trainer->SaveActor(actor_out);
  };
  auto stored = [&](const PointerTrainedEpisode& t) {
    const EpisodeResult& r = t.outcome.result;
    csv << t.stats.episode << ',' << t.world << ',' << r.seed << ',' << ActingName(t.acting) << ','
        << r.steps << ',' << r.time_s << ',' << r.coverage << ',' << (r.success ? 1 : 0) << ','
        << ToString(r.end) << ',' << t.stats.reward << ',' << t.stats.decisions << ','
        << t.stats.critic_loss << ',' << t.stats.actor_loss << ',' << t.stats.updates << ','
        << t.wall_s << '\n';
    csv.flush();  // the curve can be followed while it trains (one row per episode)
    recent.Add(t.stats.reward, r.coverage);
    const int done = trainer->episodes();
    if (done >= next_save) {
      save();
      next_save += o.save_every;
    }
    if (!o.quiet) {
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      DrawBar(done, o.episodes, recent.reward(), recent.coverage(),
              elapsed > 0 ? (done - first) / elapsed : 0.0, done >= o.episodes);
    }
  };
  if (trainer->episodes() < o.episodes) {
    TrainPointerEpisodes(*trainer, *worlds, o.robots, max_steps, o.episodes - trainer->episodes(),
                         o.jobs, stored);
  }
  csv.flush();
  save();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "trained vrptr for %d episodes (%d this run) in %.1f s: %.2f episodes/s, %lld "
      "gradient updates\ncheckpoint %s, actor %s, curve %s\n",
      trainer->episodes(), trainer->episodes() - first, elapsed,
      elapsed > 0 ? (trainer->episodes() - first) / elapsed : 0.0,
      static_cast<long long>(trainer->gradient_updates()), out.c_str(), actor_out.c_str(),
      csv_path.c_str());
  if (!o.db.empty()) {
    RunStore store(o.db);
    std::ifstream in(out, std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                     std::istreambuf_iterator<char>());
    NewCheckpoint checkpoint;
    checkpoint.name = o.algo + "-" + o.world;
    checkpoint.algo = o.algo;
    checkpoint.episode = trainer->episodes();
    checkpoint.config_json = PointerConfigToJson(trainer->config());
    const CheckpointId id = store.SaveCheckpoint(checkpoint, bytes);
    std::printf("stored as checkpoint %lld in %s\n", static_cast<long long>(id.value),
                o.db.c_str());
  }
  return 0;
}

}  // namespace

int RunTrain(const TrainOptions& o) {
  if (o.algo == "vrptr") return RunPointerTrain(o);
  if (o.algo == "walls") return RunWallTrain(o);
  const std::optional<Algo> algo = ParseAlgo(o.algo);
  if (!algo) throw UsageError("--algo: unknown algorithm " + o.algo);
  SetTorchThreads(o.threads);
  const TrainPaths paths = PathsOf(o);
  const std::string &out = paths.out, &actor_out = paths.actor_out, &csv_path = paths.csv;

  std::unique_ptr<Trainer> trainer;
  if (!o.resume.empty()) {
    try {
      trainer = Trainer::Load(o.resume);
    } catch (const std::runtime_error& e) {
      throw UsageError(std::string("--resume: ") + e.what());
    }
    if (trainer->config().algo != *algo) {
      throw UsageError("--resume: the checkpoint is " +
                       std::string(AlgoName(trainer->config().algo)) + ", not " + o.algo);
    }
  } else {
    LearnerConfig config;
    config.algo = *algo;
    config.seed = o.seed;
    config.robots = o.robots;
    config.max_steps = o.max_steps > 0 ? o.max_steps : 20;
    config.updates_per_episode = o.updates_per_episode;
    trainer = std::make_unique<Trainer>(config);
  }
  std::unique_ptr<TrainingWorlds> worlds;
  try {
    worlds = std::make_unique<TrainingWorlds>(SplitCommaList(o.world), trainer->config().seed);
  } catch (const std::exception& e) {
    throw UsageError(std::string("--world: ") + e.what());
  }

  const bool append = !o.resume.empty() && std::filesystem::exists(csv_path);
  std::ofstream csv(csv_path, append ? std::ios::app : std::ios::trunc);
  if (!csv) throw UsageError("--csv: cannot write " + csv_path);
  if (!append) {
    csv << "episode,world,seed,steps,reward,coverage,known_fraction,success,end,critic_loss,"
           "actor_loss,updates,sim_time_s,wall_s\n";
  }

  RecentMeans recent;
  const auto start = std::chrono::steady_clock::now();
  const int first = trainer->episodes();
  auto save = [&] {
    trainer->Save(out);
    trainer->SaveActor(actor_out);
  };
  while (trainer->episodes() < o.episodes) {
    const auto episode_start = std::chrono::steady_clock::now();
    const TrainedEpisode t = TrainOneEpisode(*trainer, *worlds);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - episode_start).count();
    const EpisodeResult& r = t.outcome.result;
    csv << t.summary.episode << ',' << t.world << ',' << r.seed << ',' << t.summary.steps << ','
        << t.summary.reward << ',' << r.coverage << ',' << t.outcome.known_fraction << ','
        << (r.success ? 1 : 0) << ',' << ToString(r.end) << ',' << t.summary.update.critic_loss
        << ',' << t.summary.update.actor_loss << ',' << t.summary.update.updates << ',' << r.time_s
        << ',' << wall << '\n';
    csv.flush();
    recent.Add(t.summary.reward, r.coverage);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const int done = trainer->episodes();
    if (done % o.save_every == 0) save();
    if (!o.quiet) {
      DrawBar(done, o.episodes, recent.reward(), recent.coverage(),
              elapsed > 0 ? (done - first) / elapsed : 0.0, done >= o.episodes);
    }
  }
  save();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "trained %s for %d episodes (%d this run) in %.1f s: %.2f episodes/s, %lld "
      "gradient updates\ncheckpoint %s, actor %s, curve %s\n",
      o.algo.c_str(), trainer->episodes(), trainer->episodes() - first, elapsed,
      elapsed > 0 ? (trainer->episodes() - first) / elapsed : 0.0,
      static_cast<long long>(trainer->gradient_updates()), out.c_str(), actor_out.c_str(),
      csv_path.c_str());
  if (!o.db.empty()) {
    RunStore store(o.db);
    const std::vector<uint8_t> bytes = trainer->SaveToBytes();
    NewCheckpoint checkpoint;
    checkpoint.name = o.algo + "-" + o.world;
    checkpoint.algo = o.algo;
    checkpoint.episode = trainer->episodes();
    checkpoint.config_json = ConfigToJson(trainer->config());
    const CheckpointId id = store.SaveCheckpoint(checkpoint, bytes);
    std::printf("stored as checkpoint %lld in %s\n", static_cast<long long>(id.value),
                o.db.c_str());
  }
  return 0;
}

}  // namespace vorex
