#pragma once
// INTERNAL to vorex_learned (includes torch): the networks of vrptr, the Voronoi-recurrent
// pointer policy. Only the .cc files of policy/learned/ include this header.
//
// Shapes: T decision rounds, B sequences (one robot each), K candidate slots, F candidate
// features, G robot features, H hidden units. "mask" [T, B, K] is 1 on real slots.

#include <torch/torch.h>

#include <tuple>

namespace vorex::learned {

// Candidate encoder shared by actor and critics: a per-candidate MLP over the candidate's and
// the robot's features, one residual self-attention layer over the candidates (masked, no
// positional input: permuting the slots permutes the outputs), and a residual feed-forward.
// Returns the candidate embeddings [T, B, K, H] and their masked mean [T, B, H].
class CandidateEncoderImpl : public torch::nn::Module {
 public:
  CandidateEncoderImpl(int64_t features, int64_t robot_features, int64_t hidden);
  std::tuple<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x,
                                                   const torch::Tensor& robot,
                                                   const torch::Tensor& mask);

 private:
  int64_t hidden_;
  torch::nn::Linear in1_{nullptr}, in2_{nullptr}, q_{nullptr}, k_{nullptr}, v_{nullptr},
      o_{nullptr}, ff1_{nullptr}, ff2_{nullptr};
  torch::nn::LayerNorm norm1_{nullptr}, norm2_{nullptr};
};
TORCH_MODULE(CandidateEncoder);

// The actor: the encoder, a GRU over the rounds fed with the pooled embedding and the robot's
// features, and a pointer: logit_k = <W h_t, e_k> / sqrt(H) + prior_weight * prior_k, -1e9 on
// padded slots. With "zero_query" W starts at zero, so that an untrained actor's logits are the
// prior alone.
class PointerActorImpl : public torch::nn::Module {
 public:
  PointerActorImpl(int64_t features, int64_t robot_features, int64_t hidden, double prior_weight,
                   bool zero_query = true);
  // Returns logits [T, B, K] and the last hidden state [1, B, H]; "h0" [1, B, H] or undefined
  // (zeros).
  std::tuple<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x,
                                                   const torch::Tensor& robot,
                                                   const torch::Tensor& mask,
                                                   const torch::Tensor& prior,
                                                   const torch::Tensor& h0);
  // The learned part's query projection (zero at construction) and the prior's weight.
  torch::nn::Linear query{nullptr};
  torch::Tensor prior_weight;

 private:
  int64_t hidden_;
  CandidateEncoder encoder_{nullptr};
  torch::nn::Linear robot_in_{nullptr};
  torch::nn::GRU gru_{nullptr};
};
TORCH_MODULE(PointerActor);

// A critic: a value for every candidate slot, Q(s, k) [T, B, K], from the encoder over the
// candidate features with the privileged feature appended (F + 1) and the robot's features.
class PointerCriticImpl : public torch::nn::Module {
 public:
  PointerCriticImpl(int64_t features, int64_t robot_features, int64_t hidden);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& robot,
                        const torch::Tensor& mask);

 private:
  CandidateEncoder encoder_{nullptr};
  torch::nn::Linear head1_{nullptr}, head2_{nullptr};
};
TORCH_MODULE(PointerCritic);

}  // namespace vorex::learned
