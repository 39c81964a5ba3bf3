#include "policy/learned/pointer_network.h"

#include <cmath>

namespace vorex::learned {

namespace nn = torch::nn;
using torch::Tensor;

CandidateEncoderImpl::CandidateEncoderImpl(int64_t features, int64_t robot_features, int64_t hidden)
    : hidden_(hidden) {
  in1_ = register_module("in1", nn::Linear(features + robot_features, hidden));
  in2_ = register_module("in2", nn::Linear(hidden, hidden));
  q_ = register_module("q", nn::Linear(hidden, hidden));
  k_ = register_module("k", nn::Linear(hidden, hidden));
  v_ = register_module("v", nn::Linear(hidden, hidden));
  o_ = register_module("o", nn::Linear(hidden, hidden));
  ff1_ = register_module("ff1", nn::Linear(hidden, hidden));
  ff2_ = register_module("ff2", nn::Linear(hidden, hidden));
  norm1_ = register_module("norm1", nn::LayerNorm(nn::LayerNormOptions({hidden})));
  norm2_ = register_module("norm2", nn::LayerNorm(nn::LayerNormOptions({hidden})));
}

std::tuple<Tensor, Tensor> CandidateEncoderImpl::forward(const Tensor& x, const Tensor& robot,
                                                         const Tensor& mask) {
  const int64_t K = x.size(2);
  const Tensor r = robot.unsqueeze(2).expand({robot.size(0), robot.size(1), K, robot.size(2)});
  Tensor e = torch::relu(in2_(torch::relu(in1_(torch::cat({x, r}, 3)))));
  // Masked single-head attention; slot 0 always attends so that an all-padded step (a padded
  // time step) stays finite.
  Tensor attend = mask.clone();
  attend.select(2, 0).fill_(1.0);
  const Tensor scores =
      torch::matmul(q_(e), k_(e).transpose(2, 3)) / std::sqrt(static_cast<double>(hidden_)) +
      (attend.unsqueeze(2) - 1.0) * 1e9;
  e = norm1_(e + o_(torch::matmul(torch::softmax(scores, 3), v_(e))));
  e = norm2_(e + ff2_(torch::relu(ff1_(e))));
  const Tensor m = mask.unsqueeze(3);
  const Tensor pooled = (e * m).sum(2) / m.sum(2).clamp_min(1.0);
  return {e, pooled};
}

PointerActorImpl::PointerActorImpl(int64_t features, int64_t robot_features, int64_t hidden,
                                   double prior_weight, bool zero_query)
    : hidden_(hidden) {
  encoder_ = register_module("encoder", CandidateEncoder(features, robot_features, hidden));
  robot_in_ = register_module("robot_in", nn::Linear(robot_features, hidden));
  gru_ = register_module("gru", nn::GRU(nn::GRUOptions(2 * hidden, hidden)));
  query = register_module("query", nn::Linear(hidden, hidden));
  this->prior_weight =
      register_parameter("prior_weight", torch::full({1}, prior_weight), /*requires_grad=*/false);
  if (zero_query) {
    torch::NoGradGuard no_grad;
    query->weight.zero_();
    query->bias.zero_();
  }
}

std::tuple<Tensor, Tensor> PointerActorImpl::forward(const Tensor& x, const Tensor& robot,
                                                     const Tensor& mask, const Tensor& prior,
                                                     const Tensor& h0) {
  const auto [e, pooled] = encoder_(x, robot, mask);
  const Tensor input = torch::cat({pooled, torch::relu(robot_in_(robot))}, 2);
  Tensor out, hT;
  if (h0.defined()) {
    std::tie(out, hT) = gru_(input, h0);
  } else {
    std::tie(out, hT) = gru_(input);
  }
  const Tensor learned = torch::matmul(e, query(out).unsqueeze(3)).squeeze(3) /
                         std::sqrt(static_cast<double>(hidden_));
  const Tensor logits = learned + prior_weight * prior + (mask - 1.0) * 1e9;
  return {logits, hT};
}

PointerCriticImpl::PointerCriticImpl(int64_t features, int64_t robot_features, int64_t hidden) {
  encoder_ = register_module("encoder", CandidateEncoder(features + 1, robot_features, hidden));
  head1_ = register_module("head1", nn::Linear(2 * hidden, hidden));
  head2_ = register_module("head2", nn::Linear(hidden, 1));
}

Tensor PointerCriticImpl::forward(const Tensor& x, const Tensor& robot, const Tensor& mask) {
  const auto [e, pooled] = encoder_(x, robot, mask);
  const Tensor p = pooled.unsqueeze(2).expand_as(e);
  return head2_(torch::relu(head1_(torch::cat({e, p}, 3)))).squeeze(3);
}

}  // namespace vorex::learned
