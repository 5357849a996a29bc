#include "cbtrl/nn/mlp.h"

#include <cmath>
#include <stdexcept>

namespace cbtrl::nn {

namespace {

char code(Activation a) {
  switch (a) {
    case Activation::Tanh:
      return 't';
    case Activation::ReLU:
      return 'r';
    case Activation::Identity:
      return 'i';
  }
  return '?';
}

void activate(Matrix& z, Activation a) {
  switch (a) {
    case Activation::Tanh:
      z = z.array().tanh();
      break;
    case Activation::ReLU:
      z = z.array().max(0.0f);
      break;
    case Activation::Identity:
      break;
  }
}

// d(out)/d(pre-activation), written in terms of the activation's output.
void multiplyByDerivative(Matrix& delta, const Matrix& out, Activation a) {
  switch (a) {
    case Activation::Tanh:
      delta.array() *= 1.0f - out.array().square();
      break;
    case Activation::ReLU:
      delta.array() *= (out.array() > 0.0f).cast<float>();
      break;
    case Activation::Identity:
      break;
  }
}

}  // namespace

MlpSpec mlpSpec(int inputs, std::vector<int> hidden, int outputs, Activation hidden_activation, float output_gain) {
  MlpSpec s;
  s.inputs = inputs;
  s.hidden = std::move(hidden);
  s.outputs = outputs;
  s.hidden_activation = hidden_activation;
  s.output_gain = output_gain;
  return s;
}

Mlp::Mlp(const MlpSpec& spec, std::uint64_t seed) : spec_(spec) {
  if (spec.inputs <= 0 || spec.outputs <= 0) throw std::invalid_argument("Mlp: inputs and outputs must be positive");
  sizes_.push_back(spec.inputs);
  for (const int h : spec.hidden) {
    if (h <= 0) throw std::invalid_argument("Mlp: hidden sizes must be positive");
    sizes_.push_back(h);
    activations_.push_back(spec.hidden_activation);
  }
  sizes_.push_back(spec.outputs);
  activations_.push_back(spec.output_activation);

  signature_ = "mlp " + std::to_string(sizes_[0]);
  std::size_t n = 0;
  for (int l = 0; l < layers(); ++l) {
    offsets_.push_back(n);
    n += static_cast<std::size_t>(sizes_[l + 1]) * (sizes_[l] + 1);
    signature_ += '-';
    signature_ += std::to_string(sizes_[l + 1]);
    signature_ += code(activations_[l]);
  }
  params_.assign(n, 0.0f);
  grads_.assign(n, 0.0f);

  std::mt19937_64 rng(seed);
  for (int l = 0; l < layers(); ++l) {
    const bool last = l == layers() - 1;
    initialise(weights(params_, l), spec.init, last ? spec.output_gain : spec.hidden_gain, rng);
  }
}

Eigen::Map<Matrix> Mlp::weights(Store& store, int l) { return {store.data() + offsets_[l], sizes_[l + 1], sizes_[l]}; }
Eigen::Map<const Matrix> Mlp::weights(const Store& store, int l) const {
  return {store.data() + offsets_[l], sizes_[l + 1], sizes_[l]};
}
Eigen::Map<Vector> Mlp::bias(Store& store, int l) {
  return {store.data() + offsets_[l] + static_cast<std::size_t>(sizes_[l + 1]) * sizes_[l], sizes_[l + 1]};
}
Eigen::Map<const Vector> Mlp::bias(const Store& store, int l) const {
  return {store.data() + offsets_[l] + static_cast<std::size_t>(sizes_[l + 1]) * sizes_[l], sizes_[l + 1]};
}

void Mlp::zeroGradients() { std::fill(grads_.begin(), grads_.end(), 0.0f); }

const Matrix& Mlp::forward(const ConstMatrixRef& x, MlpCache& cache) const {
  if (x.rows() != inputs()) {
    throw std::invalid_argument("Mlp::forward: input has " + std::to_string(x.rows()) + " rows, network " + signature_ +
                                " takes " + std::to_string(inputs()));
  }
  cache.activations.resize(layers() + 1);
  cache.activations[0] = x;
  for (int l = 0; l < layers(); ++l) {
    Matrix& out = cache.activations[l + 1];
    out.resize(sizes_[l + 1], x.cols());
    out.noalias() = weights(params_, l) * cache.activations[l];
    out.colwise() += bias(params_, l);
    activate(out, activations_[l]);
  }
  return cache.activations.back();
}

void Mlp::backward(MlpCache& cache, const ConstMatrixRef& d_output, Matrix* d_input) {
  if (cache.activations.size() != static_cast<std::size_t>(layers()) + 1 || d_output.rows() != outputs() ||
      d_output.cols() != cache.activations.back().cols()) {
    throw std::invalid_argument("Mlp::backward: gradient shape does not match the last forward pass");
  }
  cache.deltas.resize(layers());
  for (int l = layers() - 1; l >= 0; --l) {
    Matrix& delta = cache.deltas[l];
    if (l == layers() - 1) delta = d_output;
    multiplyByDerivative(delta, cache.activations[l + 1], activations_[l]);
    weights(grads_, l).noalias() += delta * cache.activations[l].transpose();
    bias(grads_, l) += delta.rowwise().sum();
    if (l > 0) {
      cache.deltas[l - 1].resize(sizes_[l], delta.cols());
      cache.deltas[l - 1].noalias() = weights(params_, l).transpose() * delta;
    } else if (d_input) {
      d_input->resize(sizes_[0], delta.cols());
      d_input->noalias() = weights(params_, 0).transpose() * delta;
    }
  }
}

ParameterSnapshot Mlp::snapshot(std::uint64_t version) const {
  return {version, signature_, std::vector<float>(params_.begin(), params_.end())};
}

void Mlp::load(const ParameterSnapshot& snapshot) { loadParameters(snapshot.values, snapshot.signature); }

void Mlp::loadParameters(std::span<const float> values, const std::string& signature) {
  if (signature != signature_) {
    throw SnapshotError("parameters for '" + signature + "' cannot load into network '" + signature_ + "'");
  }
  if (values.size() != params_.size()) {
    throw SnapshotError("network '" + signature_ + "' has " + std::to_string(params_.size()) + " parameters, got " +
                        std::to_string(values.size()));
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw SnapshotError("parameter " + std::to_string(i) + " of '" + signature_ + "' is not finite");
    }
  }
  std::copy(values.begin(), values.end(), params_.begin());
}

double Mlp::flopsPerSample() const {
  // Forward W*x, backward dW = delta*x^T and dx = W^T*delta (not for the first layer).
  double flops = 0;
  for (int l = 0; l < layers(); ++l) {
    const double macs = static_cast<double>(sizes_[l]) * sizes_[l + 1];
    flops += 2 * macs * (l == 0 ? 2 : 3);
  }
  return flops;
}

}  // namespace cbtrl::nn
