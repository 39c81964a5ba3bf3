#include "policy/learned/wall_model.h"

#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <numeric>
#include <stdexcept>

#include "policy/learned/learned_strategies.h"
#include "policy/learned/networks.h"

namespace vorex {
namespace {

constexpr const char* kWallFormat = "vorex-walls-1";

torch::nn::Sequential MakeNet(int channels) {
  torch::nn::Sequential net;
  int in = 3;
  for (const int dilation : {1, 2, 4, 8}) {
    net->push_back(torch::nn::Conv2d(
        torch::nn::Conv2dOptions(in, channels, 3).padding(dilation).dilation(dilation)));
    net->push_back(torch::nn::ReLU());
    in = channels;
  }
  net->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(in, 1, 1)));
  return net;
}

// [3, height, width] one-hot of the states.
torch::Tensor OneHot(const std::vector<uint8_t>& state, int width, int height) {
  torch::Tensor x = torch::zeros({3, height, width});
  float* p = x.data_ptr<float>();
  const int64_t plane = int64_t{width} * height;
  for (int64_t i = 0; i < plane; ++i) p[state[i] * plane + i] = 1.0f;
  return x;
}

torch::Tensor Bytes(const std::vector<uint8_t>& v, int width, int height) {
  torch::Tensor t = torch::empty({1, height, width});
  float* p = t.data_ptr<float>();
  for (size_t i = 0; i < v.size(); ++i) p[i] = v[i];
  return t;
}

}  // namespace

struct WallModel::Impl {
  torch::nn::Sequential net{nullptr};
  std::unique_ptr<torch::optim::Adam> optimizer;
};

void AppendWallCrops(const CoarseMap& view, const std::vector<uint8_t>& labels, int crop, int count,
                     std::mt19937_64& rng, std::vector<WallSample>& out) {
  std::vector<int> band;
  for (int i = 0; i < static_cast<int>(view.band().size()); ++i) {
    if (view.band()[i]) band.push_back(i);
  }
  if (band.empty()) return;
  std::uniform_int_distribution<size_t> pick(0, band.size() - 1);
  for (int k = 0; k < count; ++k) {
    const int centre = band[pick(rng)];
    const int cx = centre % view.width() - crop / 2, cy = centre / view.width() - crop / 2;
    WallSample s;
    s.width = s.height = crop;
    const size_t n = static_cast<size_t>(crop) * crop;
    s.state.assign(n, CoarseMap::kUnknownState);
    s.band.assign(n, 0);
    s.label.assign(n, 1);
    for (int y = 0; y < crop; ++y) {
      const int vy = cy + y;
      if (vy < 0 || vy >= view.height()) continue;
      for (int x = 0; x < crop; ++x) {
        const int vx = cx + x;
        if (vx < 0 || vx >= view.width()) continue;
        const size_t v = static_cast<size_t>(vy) * view.width() + vx;
        const size_t i = static_cast<size_t>(y) * crop + x;
        s.state[i] = view.state()[v];
        s.band[i] = view.band()[v];
        s.label[i] = labels[v];
      }
    }
    out.push_back(std::move(s));
  }
}

WallModel::WallModel(WallModelConfig config) : config_(config), impl_(std::make_unique<Impl>()) {
  if (config_.channels < 1 || config_.band_cells < 1 || config_.margin_cells < 0) {
    throw std::invalid_argument("WallModel: channels and band_cells >= 1, margin_cells >= 0");
  }
  torch::manual_seed(config_.seed);
  impl_->net = MakeNet(config_.channels);
  impl_->net->eval();
}

WallModel::~WallModel() = default;

void WallModel::Save(const std::string& path) const {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(kWallFormat)));
  archive.write("channels", c10::IValue(static_cast<int64_t>(config_.channels)));
  archive.write("band_cells", c10::IValue(static_cast<int64_t>(config_.band_cells)));
  archive.write("margin_cells", c10::IValue(static_cast<int64_t>(config_.margin_cells)));
  torch::serialize::OutputArchive net;
  impl_->net->save(net);
  archive.write("net", net);
  archive.save_to(path);
}

std::unique_ptr<WallModel> WallModel::Load(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw std::runtime_error("wall model " + path + " does not exist");
  }
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const std::exception&) {
    throw std::runtime_error("wall model " + path + " does not load (corrupt?)");
  }
  if (learned::ReadString(archive, "format", path) != kWallFormat) {
    throw std::runtime_error("wall model " + path + " is not a vorex wall model");
  }
  WallModelConfig config;
  config.channels = static_cast<int>(learned::ReadInt(archive, "channels", path));
  config.band_cells = static_cast<int>(learned::ReadInt(archive, "band_cells", path));
  config.margin_cells = static_cast<int>(learned::ReadInt(archive, "margin_cells", path));
  if (config.channels < 1 || config.channels > 256 || config.band_cells < 1 ||
      config.band_cells > 100 || config.margin_cells < 0 || config.margin_cells > 200) {
    throw std::runtime_error("wall model " + path + " has a bad configuration");
  }
  auto model = std::make_unique<WallModel>(config);
  try {
    torch::serialize::InputArchive net;
    if (!archive.try_read("net", net)) throw std::runtime_error("no net");
    model->impl_->net->load(net);
  } catch (const std::exception& e) {
    throw std::runtime_error("wall model " + path + ": the network does not load (" +
                             std::string(e.what()).substr(0, 200) + ")");
  }
  model->impl_->net->eval();
  return model;
}

std::vector<float> WallModel::OccupiedProbability(const CoarseMap& view) const {
  if (view.empty()) return {};
  torch::NoGradGuard no_grad;
  const torch::Tensor x = OneHot(view.state(), view.width(), view.height()).unsqueeze(0);
  const torch::Tensor p = torch::sigmoid(impl_->net->forward(x)).contiguous();
  const float* data = p.data_ptr<float>();
  return std::vector<float>(data, data + view.state().size());
}

double WallModel::TrainEpoch(const std::vector<WallSample>& samples, int batch, double lr,
                             std::mt19937_64& rng) {
  if (samples.empty()) return 0.0;
  if (!impl_->optimizer) {
    impl_->optimizer = std::make_unique<torch::optim::Adam>(impl_->net->parameters(),
                                                            torch::optim::AdamOptions(lr));
  }
  for (auto& group : impl_->optimizer->param_groups()) {
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  }
  impl_->net->train();
  std::vector<size_t> order(samples.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  double total = 0.0;
  int steps = 0;
  for (size_t start = 0; start < order.size(); start += batch) {
    std::vector<torch::Tensor> xs, ys, ms;
    for (size_t k = start; k < std::min(order.size(), start + batch); ++k) {
      const WallSample& s = samples[order[k]];
      xs.push_back(OneHot(s.state, s.width, s.height));
      ys.push_back(Bytes(s.label, s.width, s.height));
      ms.push_back(Bytes(s.band, s.width, s.height));
    }
    const torch::Tensor logits = impl_->net->forward(torch::stack(xs));
    const torch::Tensor y = torch::stack(ys), m = torch::stack(ms);
    const torch::Tensor per_cell =
        torch::binary_cross_entropy_with_logits(logits, y, {}, {}, torch::Reduction::None);
    const torch::Tensor loss = (per_cell * m).sum() / m.sum().clamp_min(1.0);
    impl_->optimizer->zero_grad();
    loss.backward();
    impl_->optimizer->step();
    total += loss.item<double>();
    ++steps;
  }
  impl_->net->eval();
  return total / std::max(1, steps);
}

WallScores WallModel::Score(const std::vector<WallSample>& samples, double threshold) const {
  torch::NoGradGuard no_grad;
  WallScores out;
  double loss = 0.0;
  for (const WallSample& s : samples) {
    const torch::Tensor logits =
        impl_->net->forward(OneHot(s.state, s.width, s.height).unsqueeze(0)).contiguous();
    const float* z = logits.data_ptr<float>();
    for (size_t i = 0; i < s.state.size(); ++i) {
      if (!s.band[i]) continue;
      const double p = 1.0 / (1.0 + std::exp(-static_cast<double>(z[i])));
      const bool wall = s.label[i] != 0, said = p >= threshold;
      loss -= wall ? std::log(std::max(p, 1e-7)) : std::log(std::max(1.0 - p, 1e-7));
      ++out.cells;
      out.walls += wall;
      out.predicted += said;
      out.hits += wall && said;
    }
  }
  out.loss = out.cells > 0 ? loss / static_cast<double>(out.cells) : 0.0;
  return out;
}

std::shared_ptr<const WallPredictor> LoadShippedWallPredictor() {
  return WallModel::Load(ShippedPolicyPath("walls"));
}

}  // namespace vorex
