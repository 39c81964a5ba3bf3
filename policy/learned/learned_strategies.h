#pragma once
// The learned strategies (vrptr, vrmatd3, rmatd3, matd3, mappo) for MakeStrategy. Torch stays
// inside the vorex_learned library: nothing here (or in any public header of policy/learned/)
// includes it.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "policy/strategy.h"

namespace vorex {

// The learned algorithms, in the order `vorex eval` lists them.
std::vector<std::string> LearnedStrategyNames();

// Adds every learned strategy to MakeStrategy (RegisterStrategy). Call once at start-up, before
// any MakeStrategy from another thread. With an empty StrategyOptions::policy a strategy loads
// its shipped checkpoint (ShippedPolicyPath); a checkpoint that is missing or does not load
// throws std::runtime_error naming the file.
void RegisterLearnedStrategies();

// The directory of the shipped checkpoints: $VOREX_POLICY_DIR when set, else the source tree's
// policies/ (fixed at build time).
std::string ShippedPolicyDir();
// ShippedPolicyDir() + "/" + algo + ".pt".
std::string ShippedPolicyPath(std::string_view algo);

// The strategy of the actor in checkpoint "path" (a training checkpoint or an actor-only one),
// acting greedily (no exploration noise; MAPPO takes its Gaussian's mean). With a non-empty
// "expected_algo" the checkpoint must be of that algorithm. Throws std::runtime_error naming the
// file when it is missing, corrupt or of another algorithm.
std::unique_ptr<Strategy> LoadLearnedStrategy(const std::string& path,
                                              std::string_view expected_algo = "");

// Torch's intra-op threads for every learned strategy and trainer in this process (default 1:
// deterministic, and `vorex eval --jobs` already runs episodes in parallel).
void SetTorchThreads(int threads);

}  // namespace vorex
