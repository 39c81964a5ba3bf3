#pragma once
// The learned wall predictor (policy/wall_prediction.h): a small fully convolutional network on
// the coarse view of the merged map (three one-hot channels: unknown, free, occupied) that
// gives, per coarse cell, the probability of a wall. Four 3x3 convolutions dilated 1, 2, 4 and
// 8 (a receptive field of 31 cells, 3.1 m) and a 1x1 head; trained with a binary cross-entropy
// on the band cells of crops of merged maps met during episodes, labelled by the ground truth.
// Torch stays in the .cc: this header does not include it.

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "policy/wall_prediction.h"

namespace vorex {

// One training crop of a coarse view: its states, band flags and ground-truth labels.
struct WallSample {
  int width = 0, height = 0;
  std::vector<uint8_t> state, band, label;
};

// Appends up to "count" crops of "crop" x "crop" cells (smaller where the view is), each centred
// on a band cell of "view" drawn from "rng"; "labels" is view.Labels(truth).
void AppendWallCrops(const CoarseMap& view, const std::vector<uint8_t>& labels, int crop, int count,
                     std::mt19937_64& rng, std::vector<WallSample>& out);

struct WallModelConfig {
  int channels = 16;      // per hidden convolution
  int band_cells = 5;     // the band it is trained on and predicts (0.5 m at 0.1 m)
  int margin_cells = 16;  // the crop margin around the known part (its receptive field's half)
  uint64_t seed = 1;
};

// Precision and recall of "wall" at a threshold, over the band cells of samples.
struct WallScores {
  double loss = 0.0;  // mean binary cross-entropy per band cell
  int64_t cells = 0, walls = 0, predicted = 0, hits = 0;
  double precision() const { return predicted > 0 ? double(hits) / double(predicted) : 0.0; }
  double recall() const { return walls > 0 ? double(hits) / double(walls) : 0.0; }
};

class WallModel final : public WallPredictor {
 public:
  explicit WallModel(WallModelConfig config);
  ~WallModel() override;
  WallModel(const WallModel&) = delete;
  WallModel& operator=(const WallModel&) = delete;

  // Throws std::runtime_error naming "path" when it is missing, corrupt or not a wall model.
  static std::unique_ptr<WallModel> Load(const std::string& path);
  void Save(const std::string& path) const;

  const WallModelConfig& config() const { return config_; }
  std::vector<float> OccupiedProbability(const CoarseMap& view) const override;
  int band_cells() const override { return config_.band_cells; }
  int margin_cells() const override { return config_.margin_cells; }

  // One pass over "samples" in an order drawn from "rng", "batch" crops per Adam step at
  // learning rate "lr"; the mean loss of the pass.
  double TrainEpoch(const std::vector<WallSample>& samples, int batch, double lr,
                    std::mt19937_64& rng);
  WallScores Score(const std::vector<WallSample>& samples, double threshold) const;

 private:
  struct Impl;
  WallModelConfig config_;
  std::unique_ptr<Impl> impl_;
};

// The loader SetWallPredictorLoader installs: WallModel::Load of ShippedPolicyPath("walls").
std::shared_ptr<const WallPredictor> LoadShippedWallPredictor();

}  // namespace vorex
