#pragma once
// Pictures of episodes: the explored map with each robot's trajectory and goals in its own
// colour, the picture a person looks at first.

#include <filesystem>
#include <span>
#include <vector>

#include "sim/episode_runner.h"
#include "sim/world.h"

namespace vorex {

// A box in picture coordinates (x right, y down, any unit): top-left corner and size.
struct LabelBox {
  double x = 0.0;
  double y = 0.0;
  double w = 0.0;
  double h = 0.0;
};
bool Overlaps(const LabelBox& a, const LabelBox& b);

// A label that may be drawn at "box". Candidates are considered by "priority" (lower first),
// then "order", then their index.
struct LabelCandidate {
  LabelBox box{};
  int priority = 1;
  int order = 0;
};

// Which of "candidates" to draw: greedily in the order above, a candidate is drawn when its box
// overlaps no box drawn before it and none of "keep_clear" (the marks the labels belong to).
// The drawn boxes never overlap one another; a candidate overlapping nothing is always drawn.
std::vector<bool> PlaceLabels(std::span<const LabelCandidate> candidates,
                              std::span<const LabelBox> keep_clear = {});

// Where WriteEpisodePng put things [px].
struct EpisodePngLayout {
  int width = 0;
  int height = 0;
  int title_height = 0;  // the title band: rows [0, title_height)
  int map_top = 0;       // the map: rows [map_top, map_top + map_height)
  int map_height = 0;
  int legend_top = 0;              // the legend band: rows [legend_top, height)
  int goals = 0;                   // goals drawn
  std::vector<LabelBox> labels{};  // the goal labels drawn; pairwise disjoint
};

// Writes "result" as a PNG: the title (world, robots, steps, time, coverage) in a band of its
// own above the map; the map (unknown dark grey, free white, obstacles black, the ground
// truth's walls that no robot saw in faint grey) with each robot's path as a coloured line,
// its start as a square, its goals as circles, and the Voronoi cell of its final position as a
// thin outline; goal numbers where they fit (the last goal of each robot first, then the
// others in order, each drawn only when it overlaps no label and no goal circle drawn before
// it, so they stay readable at any episode length); and a legend band below (robot colours
// and names, start, goal, cell). Throws std::runtime_error when the file cannot be written.
EpisodePngLayout WriteEpisodePng(const World& world, const EpisodeResult& result,
                                 const std::filesystem::path& png_path);

}  // namespace vorex
