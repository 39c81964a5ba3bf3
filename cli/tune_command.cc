#include "cli/tune_command.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cli/commands.h"
#include "cli/training_env.h"
#include "policy/strategy.h"

namespace vorex {
namespace {

std::vector<double> ParseWeights(const std::string& flag, const std::string& text) {
  std::vector<double> out;
  for (const std::string& item : SplitCommaList(text)) {
    try {
      size_t used = 0;
      const double w = std::stod(item, &used);
      if (used != item.size() || !(w >= 0.0)) throw std::invalid_argument(item);
      out.push_back(w);
    } catch (const std::exception&) {
      throw UsageError(flag + ": expected non-negative numbers, got \"" + item + "\"");
    }
  }
  if (out.empty()) throw UsageError(flag + ": no weight given");
  return out;
}

std::string Spec(double g, double d, double o) {
  std::ostringstream s;
  s << "utility:w_gain=" << g << ":w_distance=" << d << ":w_overlap=" << o;
  return s.str();
}

}  // namespace

void AddTuneOptions(CLI::App& app, TuneOptions& o) {
  app.add_option("--worlds", o.worlds, "Comma-separated training worlds")->capture_default_str();
  app.add_option("--seeds", o.seeds, "Episodes per world and weight set")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--first-seed", o.first_seed, "Seed of the first episode")->capture_default_str();
  app.add_option("--w-gain", o.w_gain, "Comma-separated values of w_gain")->capture_default_str();
  app.add_option("--w-distance", o.w_distance, "Comma-separated values of w_distance")
      ->capture_default_str();
  app.add_option("--w-overlap", o.w_overlap, "Comma-separated values of w_overlap")
      ->capture_default_str();
  app.add_option("--robots", o.robots, "Robots per episode")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--jobs", o.jobs, "Episodes run in parallel")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_flag("--json", o.json, "One JSON row per weight set instead of the table");
}

int RunTune(const TuneOptions& o) {
  const std::vector<double> gains = ParseWeights("--w-gain", o.w_gain);
  const std::vector<double> distances = ParseWeights("--w-distance", o.w_distance);
  const std::vector<double> overlaps = ParseWeights("--w-overlap", o.w_overlap);
  std::vector<World> worlds;
  for (const std::string& spec : SplitCommaList(o.worlds)) {
    worlds.push_back(LoadWorldOrUsageError(spec));
  }
  if (worlds.empty()) throw UsageError("--worlds: no world given");
  struct Candidate {
    std::string spec;
    double time_sum = 0.0;
    int successes = 0;
    int episodes = 0;
  };
  std::vector<Candidate> candidates;
  for (double g : gains) {
    for (double d : distances) {
      for (double w : overlaps) candidates.push_back({Spec(g, d, w)});
    }
  }
  struct Job {
    size_t candidate, world;
    uint64_t seed;
  };
  std::vector<Job> jobs;
  for (size_t c = 0; c < candidates.size(); ++c) {
    for (size_t w = 0; w < worlds.size(); ++w) {
      for (int s = 0; s < o.seeds; ++s) jobs.push_back({c, w, o.first_seed + s});
    }
  }
  std::atomic<size_t> next{0};
  std::mutex mutex;
  size_t done = 0;
  auto work = [&] {
    for (size_t j = next++; j < jobs.size(); j = next++) {
      const Job& job = jobs[j];
      const EpisodeResult r =
          RunWithStrategy(worlds[job.world], PointerEpisodeConfig(o.robots, 1000, job.seed),
                          MakeStrategy(candidates[job.candidate].spec))
              .result;
      std::lock_guard lock(mutex);
      Candidate& c = candidates[job.candidate];
      c.time_sum += r.time_s;
      c.successes += r.success ? 1 : 0;
      ++c.episodes;
      if (++done % 20 == 0 || done == jobs.size()) {
        std::fprintf(stderr, "\r%zu/%zu episodes", done, jobs.size());
        if (done == jobs.size()) std::fprintf(stderr, "\n");
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < o.jobs; ++t) threads.emplace_back(work);
  work();
  for (std::thread& t : threads) t.join();
  // Best first: most successes, then the least mean time.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) {
                     if (a.successes != b.successes) return a.successes > b.successes;
                     return a.time_sum < b.time_sum;
                   });
  for (const Candidate& c : candidates) {
    const double mean = c.episodes > 0 ? c.time_sum / c.episodes : 0.0;
    if (o.json) {
      std::printf("%s\n", nlohmann::json({{"strategy", c.spec},
                                          {"mean_time_s", mean},
                                          {"successes", c.successes},
                                          {"episodes", c.episodes}})
                              .dump()
                              .c_str());
    } else {
      std::printf("%-52s  time %7.1f s  success %d/%d\n", c.spec.c_str(), mean, c.successes,
                  c.episodes);
    }
  }
  if (!o.json) std::printf("best: %s\n", candidates.front().spec.c_str());
  return 0;
}

}  // namespace vorex
