#pragma once
// Pictures of episodes: the explored map with each robot's trajectory and goals in its own
// colour, the picture a person looks at first.

#include <filesystem>

#include "sim/episode_runner.h"
#include "sim/world.h"

namespace vorex {

// Writes "result" as a PNG: unknown dark grey, free white, obstacles black, the ground truth's
// walls that no robot saw in faint grey, each robot's path as a coloured line, its goals as
// numbered circles, its start as a square, and the Voronoi cell of its final position as a thin
// outline. Throws std::runtime_error when the file cannot be
// written.
void WriteEpisodePng(const World& world, const EpisodeResult& result,
                     const std::filesystem::path& png_path);

}  // namespace vorex
