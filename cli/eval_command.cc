#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <sstream>
#include <thread>

#include "cli/commands.h"
#include "cli/episodes.h"
#include "cli/paired_stats.h"
#include "policy/strategy.h"
#include "sim/oracle_strategy.h"
#include "storage/run_store.h"

namespace vorex {
namespace {

struct Stats {
  double mean = 0.0;
  double stddev = 0.0;
};
Stats StatsOf(const std::vector<double>& v) {
  Stats s;
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= v.size();
  for (double x : v) s.stddev += (x - s.mean) * (x - s.mean);
  s.stddev = v.size() > 1 ? std::sqrt(s.stddev / (v.size() - 1)) : 0.0;
  return s;
}

void DrawProgress(int done, int total, double elapsed_s) {
  constexpr int kWidth = 30;
  const int filled = total > 0 ? done * kWidth / total : kWidth;
  std::fprintf(stderr, "\r[%.*s%*s] %d/%d episodes  %.1f s  %.1f ep/s", filled,
               "##############################", kWidth - filled, "", done, total, elapsed_s,
               elapsed_s > 0 ? done / elapsed_s : 0.0);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

}  // namespace

void AddEvalOptions(CLI::App& app, EvalOptions& o) {
  app.add_option("--worlds", o.worlds, "Comma-separated worlds (names, random:SEED or YAML paths)")
      ->capture_default_str();
  std::string names;
  for (const auto& n : StrategyNames()) names += (names.empty() ? "" : ",") + n;
  app.add_option("--strategies", o.strategies,
                 "Comma-separated strategies; known: " + names +
                     ", and oracle (sees the ground truth: the limit, for evaluation only) and "
                     "planner[:options=N:rounds=N:...] (sees it too, and plans each round "
                     "jointly with a lookahead; sim/planner_oracle.h) and peek[:band=M] (joint "
                     "told the true walls within M metres of the known space; sim/wall_peek.h). "
                     "Parameters: utility|voronoi[:w_gain=X:w_distance=X:w_overlap=X], "
                     "joint|planner|peek[:options=N:rollout_options=N:rounds=N:target=X:"
                     "path_spacing=X:coarse=X:overhead=S:depth=M:free_path=K:walls=P] "
                     "(policy/joint_planner.h; walls=P: the learned wall predictor's walls at "
                     "probability P, policy/wall_prediction.h), "
                     "vrptr[:search=N] "
                     "(N proposals per robot for joint's round search, default 3; 0: the "
                     "network's argmax alone)")
      ->capture_default_str();
  app.add_option("--seeds", o.seeds, "Episodes per world and strategy (seeds first-seed...)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--first-seed", o.first_seed, "Seed of the first episode")->capture_default_str();
  app.add_option("--jobs", o.jobs, "Episodes run in parallel")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--policy", o.policies,
                 "Checkpoints for learned strategies, ALGO=FILE[,ALGO=FILE...] [default: the "
                 "ones shipped in policies/]");
  app.add_option("--compare", o.compare,
                 "A,B: the mean paired difference A - B in steps and time over the same seeds, "
                 "with a 95% bootstrap confidence interval (repeatable; A,B,C,D for two pairs)");
  app.add_flag("--json", o.json,
               "Print one JSON row per world and strategy (and per world and --compare pair) "
               "instead of the tables");
  app.add_option("--db", o.db,
                 "Record every episode (robots, decisions, poses, metrics, maps) in this SQLite "
                 "file, as one run whose episodes name their strategy and world; see `vorex "
                 "runs` and `vorex export`");
  AddEpisodeFlags(app, o.episode);
  AddRecordFlags(app, o.record);
}

namespace {

// --unknown-start: per world and strategy, how the robots were aligned (sim/episode_runner.h
// AlignmentTrack; robot 0, which defines "map", left out) and what not knowing the starts
// cost: the exploration time against the twin episode with the start poses known ("results"
// [i + unknown_jobs] is the twin of results[i]).
template <class KeyOf>
void PrintAlignmentTable(const EvalOptions& o, const std::vector<World>& worlds,
                         const std::vector<std::string>& strategies,
                         const std::vector<EpisodeResult>& results,
                         const std::vector<std::vector<AlignmentTrack>>& alignments,
                         size_t unknown_jobs, const KeyOf& key_of) {
  const BootstrapOptions bootstrap;
  if (!o.json) {
    std::printf(
        "\nunknown start poses (odom drift %.3g): robots other than robot0 (which defines "
        "map); errors of the last estimate; wrong: estimates accepted > 0.5 m or 5 deg off\n",
        o.episode.odom_drift);
    std::printf("%-12s %-9s %7s %9s %9s %15s %15s %6s %6s %6s %10s %10s %29s\n", "world",
                "strategy", "robots", "aligned", "at [s]", "error [m]", "error [deg]", "wrong",
                "undone", "wr.end", "known [s]", "unknown", "unknown - known [s]");
  }
  for (size_t w = 0; w < worlds.size(); ++w) {
    for (size_t s = 0; s < strategies.size(); ++s) {
      int robots = 0, aligned = 0, wrong = 0, undone = 0, wrong_at_end = 0;
      std::vector<double> at, error_m, error_deg, known_time, unknown_time, diff;
      for (size_t i = 0; i < unknown_jobs; ++i) {
        if (key_of(i) != std::make_pair(w, s)) continue;
        unknown_time.push_back(results[i].time_s);
        known_time.push_back(results[i + unknown_jobs].time_s);
        diff.push_back(results[i].time_s - results[i + unknown_jobs].time_s);
        for (size_t r = 1; r < alignments[i].size(); ++r) {
          const AlignmentTrack& a = alignments[i][r];
          ++robots;
          wrong += a.wrong;
          undone += a.undone;
          if (a.aligned_s) at.push_back(*a.aligned_s);
          if (!a.aligned_at_end) continue;
          ++aligned;
          error_m.push_back(a.error_m);
          error_deg.push_back(a.error_rad * 180.0 / std::numbers::pi);
          if (a.error_m > 0.5 || a.error_rad > 5.0 * std::numbers::pi / 180.0) ++wrong_at_end;
        }
      }
      const auto mean = [](const std::vector<double>& v) { return StatsOf(v).mean; };
      const auto max = [](const std::vector<double>& v) {
        return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
      };
      const MeanInterval d = BootstrapMeanInterval(diff, bootstrap);
      if (o.json) {
        std::cout << nlohmann::json{{"world", worlds[w].name()},
                                    {"strategy", strategies[s]},
                                    {"unknown_start", true},
                                    {"odom_drift", o.episode.odom_drift},
                                    {"confirmations", o.episode.alignment_confirmations},
                                    {"witnesses", o.episode.alignment_witnesses},
                                    {"robots", robots},
                                    {"aligned_at_end", aligned},
                                    {"aligned_s_mean", mean(at)},
                                    {"error_m_mean", mean(error_m)},
                                    {"error_m_max", max(error_m)},
                                    {"error_deg_mean", mean(error_deg)},
                                    {"error_deg_max", max(error_deg)},
                                    {"wrong", wrong},
                                    {"undone", undone},
                                    {"wrong_at_end", wrong_at_end},
                                    {"time_s_known", mean(known_time)},
                                    {"time_s_unknown", mean(unknown_time)},
                                    {"mean_diff_time_s", d.mean},
                                    {"ci_time_lo", d.lo},
                                    {"ci_time_hi", d.hi}}
                         .dump()
                  << std::endl;
        continue;
      }
      std::printf(
          "%-12s %-9s %7d %8.0f%% %9.1f %6.3f / %6.3f %6.2f / %6.2f %6d %6d %6d %10.1f %10.1f "
          "%+9.1f [%+8.1f, %+8.1f] %s\n",
          worlds[w].name().c_str(), strategies[s].c_str(), robots,
          robots ? 100.0 * aligned / robots : 0.0, mean(at), mean(error_m), max(error_m),
          mean(error_deg), max(error_deg), wrong, undone, wrong_at_end, mean(known_time),
          mean(unknown_time), d.mean, d.lo, d.hi, d.ExcludesZero() ? "*" : " ");
    }
  }
}

}  // namespace

int RunEval(const EvalOptions& o) {
  const std::vector<std::string> world_specs = SplitCommaList(o.worlds);
  const std::vector<std::string> strategies = SplitCommaList(o.strategies);
  if (world_specs.empty()) throw UsageError("--worlds: no world given");
  if (strategies.empty()) throw UsageError("--strategies: no strategy given");
  std::map<std::string, std::string> policy_of;
  for (const auto& item : SplitCommaList(o.policies)) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) {
      throw UsageError("--policy: expected ALGO=FILE, got \"" + item + "\"");
    }
    policy_of[item.substr(0, eq)] = item.substr(eq + 1);
  }
  auto policy = [&](const std::string& strategy) {
    const auto it = policy_of.find(strategy);
    return it == policy_of.end() ? std::string() : it->second;
  };
  for (const auto& s : strategies) CheckStrategy(s, "--strategies", policy(s));
  auto index_of = [&](const std::string& name) {
    const auto it = std::find(strategies.begin(), strategies.end(), name);
    return it == strategies.end() ? std::optional<size_t>()
                                  : std::optional<size_t>(it - strategies.begin());
  };
  std::vector<std::pair<size_t, size_t>> compare;
  std::vector<std::string> compare_names;
  for (const auto& c : o.compare) {
    for (auto& name : SplitCommaList(c)) compare_names.push_back(std::move(name));
  }
  if (compare_names.size() % 2 != 0) {
    throw UsageError("--compare: expected pairs A,B of strategies, got an odd number of names");
  }
  for (size_t i = 0; i < compare_names.size(); i += 2) {
    const auto a = index_of(compare_names[i]), b = index_of(compare_names[i + 1]);
    for (size_t j : {i, i + 1}) {
      if (!index_of(compare_names[j])) {
        throw UsageError("--compare: \"" + compare_names[j] + "\" is not among --strategies");
      }
    }
    if (*a == *b) throw UsageError("--compare: \"" + compare_names[i] + "\" against itself");
    compare.emplace_back(*a, *b);
  }
  const std::optional<size_t> oracle = index_of(std::string(kOracleStrategyName));
  std::vector<World> worlds;
  for (const auto& w : world_specs) worlds.push_back(LoadWorldOrUsageError(w));

  struct Job {
    size_t world;
    size_t strategy;
    uint64_t seed;
    bool known = false;  // --unknown-start's twin episode with the start poses known
  };
  std::vector<Job> jobs;
  for (size_t w = 0; w < worlds.size(); ++w) {
    for (size_t s = 0; s < strategies.size(); ++s) {
      for (int k = 0; k < o.seeds; ++k) jobs.push_back({w, s, o.first_seed + k});
    }
  }
  // --unknown-start: every episode again with its start poses known, after the others (so the
  // first jobs keep their nested order), for the exploration time they cost.
  const size_t unknown_jobs = jobs.size();
  if (o.episode.unknown_start) {
    for (size_t i = 0; i < unknown_jobs; ++i) {
      Job twin = jobs[i];
      twin.known = true;
      jobs.push_back(twin);
    }
  }
  std::vector<std::vector<AlignmentTrack>> alignments(jobs.size());
  // One run for the whole evaluation; each episode names its strategy and world.
  std::optional<RunStore> store;
  RunId run{};
  std::mutex store_mutex;  // the workers record their episodes one at a time
  if (!o.db.empty()) {
    store.emplace(o.db);
    nlohmann::json run_config = RecordedRunConfig(o.episode, o.record);
    run_config["seeds"] = o.seeds;
    run_config["first_seed"] = o.first_seed;
    run_config["worlds"] = world_specs;
    run_config["strategies"] = strategies;
    run = store->CreateRun({o.strategies, o.worlds, run_config.dump(), ""});
  }
  const EpisodeRecordingOptions recording = MakeRecordingOptions(o.record);
  std::exception_ptr failure;  // the first episode that could not be recorded
  std::vector<EpisodeResult> results(jobs.size());
  std::atomic<size_t> next{0};
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  auto worker = [&] {
    for (size_t i = next++; i < jobs.size(); i = next++) {
      const Job& job = jobs[i];
      EpisodeConfig config = MakeEpisodeConfig(o.episode, job.seed);
      if (job.known) {
        config.unknown_start = false;
        config.odom_drift = 0.0;
      }
      const std::string& strategy = strategies[job.strategy];
      EpisodeDone record = nullptr;
      if (store) {
        record = [&, i](const Coordinator& coordinator, const EpisodeResult& result,
                        const EpisodeTrace& trace) {
          std::lock_guard lock(store_mutex);
          if (failure) return;
          try {
            RecordEpisode(*store, run.value, static_cast<int>(i), config, coordinator, result,
                          trace, strategy, world_specs[job.world]);
          } catch (...) {
            failure = std::current_exception();
            next = jobs.size();  // no more episodes: the run cannot be recorded
          }
        };
      }
      results[i] = RunInProcess(worlds[job.world], strategy, config, record, policy(strategy),
                                store ? &recording : nullptr);
      results[i].explored = {};  // keep memory flat over many episodes
      for (const RobotTrack& t : results[i].tracks) alignments[i].push_back(t.alignment);
      results[i].tracks.clear();
      const int d = ++done;
      std::lock_guard lock(progress_mutex);
      DrawProgress(d, static_cast<int>(jobs.size()), elapsed());
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < std::min<int>(o.jobs, static_cast<int>(jobs.size())); ++t) {
    threads.emplace_back(worker);
  }
  for (auto& t : threads) t.join();
  if (store) {
    if (failure) {
      std::fprintf(stderr, "\n");
      store->FinishRun(run, RunStatus::kInterrupted);
      std::rethrow_exception(failure);
    }
    store->FinishRun(run);
    if (!o.json) {
      std::printf("recorded as run %lld in %s\n", static_cast<long long>(run.value), o.db.c_str());
    }
  }

  // The episode of world "w", strategy "s" and the k-th seed (jobs are in that nested order).
  auto result_of = [&](size_t w, size_t s, int k) -> const EpisodeResult& {
    return results[(w * strategies.size() + s) * static_cast<size_t>(o.seeds) + k];
  };
  // The mean over seeds of the exploration time relative to the oracle's on the same seed.
  auto time_over_oracle = [&](size_t w, size_t s) {
    double sum = 0.0;
    for (int k = 0; k < o.seeds; ++k)
      sum += result_of(w, s, k).time_s / result_of(w, *oracle, k).time_s;
    return sum / o.seeds;
  };

  // Aggregate per (world, strategy) in input order.
  if (!o.json) {
    std::printf("%d robots, %d seeds from %llu, schedule %s, target coverage %.0f%%, step cap %s\n",
                o.episode.robots, o.seeds, static_cast<unsigned long long>(o.first_seed),
                o.episode.schedule.c_str(), 100.0 * o.episode.target_coverage,
                o.episode.max_steps ? std::to_string(*o.episode.max_steps).c_str() : "none");
    std::printf("%-12s %-9s %15s %17s %15s %8s %9s %9s%s\n", "world", "strategy", "steps",
                "time [s]", "overlap [%]", "success", "coverage", "MAE90",
                oracle ? "  time/oracle" : "");
  }
  for (size_t w = 0; w < worlds.size(); ++w) {
    for (size_t s = 0; s < strategies.size(); ++s) {
      std::vector<double> steps, time, overlap, coverage;
      int successes = 0;
      for (size_t i = 0; i < jobs.size(); ++i) {
        if (jobs[i].world != w || jobs[i].strategy != s || jobs[i].known) continue;
        steps.push_back(results[i].steps);
        time.push_back(results[i].time_s);
        overlap.push_back(100.0 * results[i].overlap);
        coverage.push_back(results[i].coverage);
        successes += results[i].success ? 1 : 0;
      }
      const Stats st = StatsOf(steps), ti = StatsOf(time), ov = StatsOf(overlap),
                  co = StatsOf(coverage);
      // The paper's table 2 "MAE": mean signed error of the final coverage against the target.
      const double error = co.mean - o.episode.target_coverage;
      const double success_rate = static_cast<double>(successes) / steps.size();
      if (o.json) {
        nlohmann::json row{{"world", worlds[w].name()},
                           {"strategy", strategies[s]},
                           {"robots", o.episode.robots},
                           {"episodes", static_cast<int>(steps.size())},
                           {"schedule", o.episode.schedule},
                           {"max_steps", o.episode.max_steps ? *o.episode.max_steps : 0},
                           {"steps_mean", st.mean},
                           {"steps_std", st.stddev},
                           {"time_s_mean", ti.mean},
                           {"time_s_std", ti.stddev},
                           {"overlap_mean", ov.mean / 100.0},
                           {"overlap_std", ov.stddev / 100.0},
                           {"success_rate", success_rate},
                           {"coverage_mean", co.mean},
                           {"coverage_error", error}};
        if (oracle) row["time_oracle_ratio"] = time_over_oracle(w, s);
        std::cout << row.dump() << std::endl;
      } else {
        std::printf("%-12s %-9s %7.2f ± %5.2f %8.1f ± %6.1f %7.1f ± %5.1f %7.0f%% %8.1f%% %+8.1f%%",
                    worlds[w].name().c_str(), strategies[s].c_str(), st.mean, st.stddev, ti.mean,
                    ti.stddev, ov.mean, ov.stddev, 100.0 * success_rate, 100.0 * co.mean,
                    100.0 * error);
        if (oracle) std::printf(" %12.2f", time_over_oracle(w, s));
        std::printf("\n");
      }
    }
  }

  if (o.episode.unknown_start) {
    PrintAlignmentTable(o, worlds, strategies, results, alignments, unknown_jobs,
                        [&](size_t i) { return std::make_pair(jobs[i].world, jobs[i].strategy); });
  }

  // Paired differences A - B per world, on the same seeds.
  if (compare.empty()) return 0;
  const BootstrapOptions bootstrap;
  if (!o.json) {
    std::printf(
        "\npaired differences A - B on the same seeds: mean [%.0f%% bootstrap CI, %d "
        "resamples]; * the CI excludes 0\n",
        100.0 * bootstrap.confidence, bootstrap.resamples);
    std::printf("%-12s %-21s %4s %29s %33s\n", "world", "A - B", "n", "steps", "time [s]");
  }
  for (size_t w = 0; w < worlds.size(); ++w) {
    for (const auto& [a, b] : compare) {
      std::vector<double> steps, time;
      for (int k = 0; k < o.seeds; ++k) {
        steps.push_back(result_of(w, a, k).steps - result_of(w, b, k).steps);
        time.push_back(result_of(w, a, k).time_s - result_of(w, b, k).time_s);
      }
      const MeanInterval st = BootstrapMeanInterval(steps, bootstrap);
      const MeanInterval ti = BootstrapMeanInterval(time, bootstrap);
      if (o.json) {
        std::cout << nlohmann::json{{"world", worlds[w].name()},
                                    {"compare", {strategies[a], strategies[b]}},
                                    {"n", st.n},
                                    {"mean_diff_steps", st.mean},
                                    {"ci_steps_lo", st.lo},
                                    {"ci_steps_hi", st.hi},
                                    {"steps_ci_excludes_zero", st.ExcludesZero()},
                                    {"mean_diff_time_s", ti.mean},
                                    {"ci_time_lo", ti.lo},
                                    {"ci_time_hi", ti.hi},
                                    {"time_ci_excludes_zero", ti.ExcludesZero()},
                                    {"confidence", bootstrap.confidence},
                                    {"resamples", bootstrap.resamples}}
                         .dump()
                  << std::endl;
      } else {
        const std::string pair = strategies[a] + " - " + strategies[b];
        std::printf("%-12s %-21s %4d %+9.2f [%+8.2f, %+8.2f] %s %+9.1f [%+9.1f, %+9.1f] %s\n",
                    worlds[w].name().c_str(), pair.c_str(), st.n, st.mean, st.lo, st.hi,
                    st.ExcludesZero() ? "*" : " ", ti.mean, ti.lo, ti.hi,
                    ti.ExcludesZero() ? "*" : " ");
      }
    }
  }
  return 0;
}

}  // namespace vorex
