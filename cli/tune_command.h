#pragma once
// `vorex tune`: a grid search of utility's three weights on training worlds, so that vrptr is
// compared with a tuned heuristic and not a default one.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace vorex {

struct TuneOptions {
  // The training worlds (never the evaluation ones): the built-in three and two of vrptr's
  // training pool of random worlds (TrainingWorlds, seed 1).
  std::string worlds = "corridor,hall,office,random:1100,random:1101";
  int seeds = 6;
  uint64_t first_seed = 5001;  // apart from `vorex eval`'s seeds 1...
  std::string w_gain = "0.2,0.4,0.6";
  std::string w_distance = "0.2,0.4,0.6";
  std::string w_overlap = "0,0.2,0.4";
  int robots = 2;
  int jobs = 2;
  bool json = false;
};
void AddTuneOptions(CLI::App& app, TuneOptions& options);
int RunTune(const TuneOptions& options);

}  // namespace vorex
