#include "softlab/evolve/spiking_network.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace softlab {

bool SpikingNode::Step(double input_sum) {
  counter_ += params_.offset + input_sum;
  if (counter_ > params_.limit) {
    counter_ = 0.0;
    return true;
  }
  counter_ = std::max(0.0, counter_ - params_.decay);
  return false;
}

DutyCycle::DutyCycle(int window, double threshold) : history_(std::max(1, window), 0), threshold_(threshold) {}

bool DutyCycle::Push(bool spike) {
  count_ += (spike ? 1 : 0) - history_[next_];
  history_[next_] = spike ? 1 : 0;
  next_ = (next_ + 1) % history_.size();
  return active();
}

bool DutyCycle::active() const {
  // Compare counts, not rates: 30 of 100 is exactly 0.3 and must not activate.
  return static_cast<double>(count_) > threshold_ * static_cast<double>(history_.size()) + 1e-9;
}

bool SnnOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  if (inputs < 1 || inputs > 16) {
    why << "inputs must be 1 to 16 (got " << inputs << ")";
  } else if (hidden < 1 || hidden > 64) {
    why << "hidden nodes must be 1 to 64 (got " << hidden << ")";
  } else if (!(weight_range > 0) || !std::isfinite(weight_range)) {
    why << "weight range must be positive (got " << weight_range << ")";
  } else if (!(node.limit > 0) || !(node.decay >= 0) || !std::isfinite(node.offset + node.limit + node.decay)) {
    why << "node limit must be positive and decay zero or positive (got " << node.limit << ", " << node.decay << ")";
  } else if (!(offset_range >= 0) || !(min_limit > 0 && max_limit > min_limit) || !std::isfinite(max_limit)) {
    why << "evolved offsets need a range >= 0 and limits 0 < min < max (got " << offset_range << ", " << min_limit
        << ", " << max_limit << ")";
  } else if (window_steps < 1) {
    why << "the duty-cycle window must be at least 1 step (got " << window_steps << ")";
  } else if (!(duty_threshold >= 0 && duty_threshold < 1)) {
    why << "duty threshold must be in [0, 1) (got " << duty_threshold << ")";
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

SnnOptions ParseSnnOptions(const JsonField& field) {
  SnnOptions o;
  if (field.Has("inputs")) o.inputs = field["inputs"].Integer();
  o.neighbour_inputs = field.BoolOr("neighbour_inputs", o.neighbour_inputs);
  o.shared_networks = field.BoolOr("shared_networks", o.shared_networks);
  if (field.Has("hidden")) o.hidden = field["hidden"].Integer();
  o.weight_range = field.NumberOr("weight_range", o.weight_range);
  o.node.offset = field.NumberOr("offset", o.node.offset);
  o.node.limit = field.NumberOr("limit", o.node.limit);
  o.node.decay = field.NumberOr("decay", o.node.decay);
  o.evolve_thresholds = field.BoolOr("evolve_thresholds", o.evolve_thresholds);
  o.offset_range = field.NumberOr("offset_range", o.offset_range);
  o.min_limit = field.NumberOr("min_limit", o.min_limit);
  o.max_limit = field.NumberOr("max_limit", o.max_limit);
  if (field.Has("window_steps")) o.window_steps = field["window_steps"].Integer();
  o.duty_threshold = field.NumberOr("duty_threshold", o.duty_threshold);
  std::string error;
  if (!o.IsValid(&error)) field.Fail(error);
  return o;
}

Json SnnOptionsJson(const SnnOptions& o) {
  return {{"inputs", o.inputs},
          {"neighbour_inputs", o.neighbour_inputs},
          {"shared_networks", o.shared_networks},
          {"hidden", o.hidden},
          {"weight_range", o.weight_range},
          {"offset", o.node.offset},
          {"limit", o.node.limit},
          {"decay", o.node.decay},
          {"evolve_thresholds", o.evolve_thresholds},
          {"offset_range", o.offset_range},
          {"min_limit", o.min_limit},
          {"max_limit", o.max_limit},
          {"window_steps", o.window_steps},
          {"duty_threshold", o.duty_threshold}};
}

int NetworkInputs(const SnnOptions& o) { return o.inputs + (o.neighbour_inputs ? 2 : 0); }

int GenesPerNetwork(const SnnOptions& o) {
  return NetworkInputs(o) * o.hidden + o.hidden + (o.evolve_thresholds ? 2 * (o.hidden + 1) : 0);
}

MuscleNetwork::MuscleNetwork(const SnnOptions& o, const double* genes)
    : inputs_(NetworkInputs(o)), output_(o.node), spikes_(o.hidden, 0.0) {
  const NetworkGenes<const double> layout = NetworkGeneLayout(o, genes);
  input_weights_.assign(layout.input_weights, layout.input_weights + inputs_ * o.hidden);
  output_weights_.assign(layout.output_weights, layout.output_weights + o.hidden);
  for (int h = 0; h <= o.hidden; ++h) {
    SpikingNodeParams params = o.node;
    if (layout.thresholds != nullptr) {
      params.offset = layout.thresholds[2 * h];
      params.limit = layout.thresholds[2 * h + 1];
    }
    if (h < o.hidden) {
      hidden_.emplace_back(params);
    } else {
      output_ = SpikingNode(params);
    }
  }
}

bool MuscleNetwork::Step(const double* inputs) {
  const int hidden = static_cast<int>(hidden_.size());
  double output_sum = 0.0;
  for (int h = 0; h < hidden; ++h) {
    double sum = 0.0;
    for (int i = 0; i < inputs_; ++i) sum += input_weights_[h * inputs_ + i] * inputs[i];
    spikes_[h] = hidden_[h].Step(sum) ? 1.0 : 0.0;
    output_sum += output_weights_[h] * spikes_[h];
  }
  return output_.Step(output_sum);
}

}  // namespace softlab
