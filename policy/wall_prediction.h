#pragma once
// A learned model of unknown space for the round search (policy/joint_planner.h): which unknown
// cells just beyond the known part of the merged map are walls.
//
// The optimistic model of `joint` takes every unknown cell as free and see-through, so a
// frontier that a wall closes half a metre further on looks as promising as an open doorway.
// Told the true walls within 1 m of the known space (an evaluation-only experiment on the
// truth), `joint` explored the office 17 % faster and the hall 6 % faster (README, "The learned
// policies"). A WallPredictor guesses those walls from the known map alone.
//
// Contract. A map is seen on a coarse grid of kResolution cells (CoarseMap): a coarse cell is
// occupied when any of its map cells is an obstacle, else free when any is known free, else
// unknown. The "band" is the unknown coarse cells within band_cells (8-connected steps) of a
// known coarse cell; a predictor gives the probability that each coarse cell is occupied, and
// only band cells are read. The predictor implementation lives in policy/learned/ (torch);
// this header holds what the planner needs, and stays free of torch.

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/occupancy_grid.h"

namespace vorex {

// Calls "reached" for every cell of a grid of "size" (row-major indices) that is no seed and
// lies within "steps" 8-connected steps of one ("is_seed"), once each; returns how many.
int64_t WithinSteps(GridSize size, const std::function<bool(int)>& is_seed, int steps,
                    const std::function<void(int)>& reached);

// The coarse view of a map the wall predictor reads, cropped to the known part grown by a
// margin. States: kUnknownState, kFreeState, kOccupiedState.
class CoarseMap {
 public:
  static constexpr double kResolution = 0.1;  // [m]; maps at 0.1 m or coarser are taken as they are
  static constexpr uint8_t kUnknownState = 0, kFreeState = 1, kOccupiedState = 2;

  // "map" seen coarsely; the crop is the known coarse cells' bounding box grown by
  // "margin_cells" (clipped to the map). A map with nothing known gives an empty view.
  CoarseMap(const OccupancyGrid& map, int band_cells, int margin_cells);

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return width_ == 0 || height_ == 0; }
  const std::vector<uint8_t>& state() const { return state_; }  // row-major, width x height
  const std::vector<uint8_t>& band() const { return band_; }    // 1: a band cell
  int64_t band_count() const { return band_count_; }
  // The coarse index of map cell (x, y), or -1 outside the crop.
  int64_t CoarseIndexOf(int x, int y) const;
  // Per coarse cell 1 when "truth" (the map's geometry) has an obstacle in it, or the cell lies
  // outside the truth: what a predictor is trained to say.
  std::vector<uint8_t> Labels(const OccupancyGrid& truth) const;

 private:
  double scale_ = 1.0;   // coarse cells per map cell (<= 1)
  int x0_ = 0, y0_ = 0;  // the crop's first coarse cell
  int width_ = 0, height_ = 0;
  int map_width_ = 0, map_height_ = 0;
  std::vector<uint8_t> state_, band_;
  int64_t band_count_ = 0;
};

class WallPredictor {
 public:
  virtual ~WallPredictor() = default;
  // The probability, per coarse cell of "view", that it is occupied (size width x height; only
  // band cells need be meaningful).
  virtual std::vector<float> OccupiedProbability(const CoarseMap& view) const = 0;
  // The band and crop margin the predictor was trained with [coarse cells].
  virtual int band_cells() const = 0;
  virtual int margin_cells() const = 0;
};

// The model grid of `joint` (OptimisticModel) with the predicted walls: every unknown map cell
// whose coarse cell is a band cell predicted occupied with probability >= "threshold" becomes
// kOccupied. Deterministic for a deterministic predictor.
OccupancyGrid PredictedWallsModel(const OccupancyGrid& map, const WallPredictor& predictor,
                                  double threshold);

// The wall predictor the strategies use when asked to (joint's key walls=P): the learned
// library installs a loader of its shipped checkpoint (policies/walls.pt) at start-up
// (RegisterLearnedStrategies). ShippedWallPredictor loads it once and shares it; it throws
// std::runtime_error when no loader is installed or the checkpoint does not load.
void SetWallPredictorLoader(std::function<std::shared_ptr<const WallPredictor>()> loader);
std::shared_ptr<const WallPredictor> ShippedWallPredictor();

}  // namespace vorex
