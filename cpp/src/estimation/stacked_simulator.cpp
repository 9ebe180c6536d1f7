#include "alexcore/estimation/stacked_simulator.hpp"

namespace alexcore {

StackedSimulator::StackedSimulator(int n_parameters) : n_parameters_(n_parameters) {
  if (n_parameters < 0) throw ModelError("StackedSimulator: negative parameter count");
}

void StackedSimulator::add_record(std::shared_ptr<OutputSimulator> simulator, std::vector<int> theta_index) {
  if (!simulator) throw ModelError("StackedSimulator: record " + std::to_string(records_.size()) + " has no simulator");
  const std::string who = "StackedSimulator record " + std::to_string(records_.size());
  if (static_cast<int>(theta_index.size()) != simulator->n_parameters())
    throw ModelError(who + ": " + std::to_string(theta_index.size()) + " indices for " +
                     std::to_string(simulator->n_parameters()) + " parameters");
  for (int i : theta_index)
    if (i < 0 || i >= n_parameters_) throw ModelError(who + ": parameter index " + std::to_string(i) + " out of range");
  if (n_outputs_ >= 0 && simulator->n_outputs() != n_outputs_)
    throw ModelError(who + ": " + std::to_string(simulator->n_outputs()) + " outputs, the others have " +
                     std::to_string(n_outputs_));
  n_outputs_ = simulator->n_outputs();
  records_.push_back({std::move(simulator), std::move(theta_index), n_samples_});
  n_samples_ += records_.back().simulator->n_samples();
}

VectorX StackedSimulator::gather(const Record& record, const VectorX& theta) const {
  VectorX t(record.theta_index.size());
  for (size_t i = 0; i < record.theta_index.size(); ++i) t[i] = theta[record.theta_index[i]];
  return t;
}

void StackedSimulator::simulate(const VectorX& theta, MatrixX& Y) {
  if (theta.size() != n_parameters_) throw ModelError("StackedSimulator: wrong theta length");
  Y.resize(n_samples_, std::max(n_outputs_, 0));
  MatrixX Yr;
  for (Record& r : records_) {
    r.simulator->simulate(gather(r, theta), Yr);
    Y.middleRows(r.first_row, Yr.rows()) = Yr;
  }
}

std::unique_ptr<OutputSimulator> StackedSimulator::clone() const {
  auto s = std::make_unique<StackedSimulator>(n_parameters_);
  for (const Record& r : records_) {
    std::unique_ptr<OutputSimulator> c = r.simulator->clone();
    if (!c) return nullptr;
    s->add_record(std::shared_ptr<OutputSimulator>(std::move(c)), r.theta_index);
  }
  return s;
}

bool StackedSimulator::sensitivities(const VectorX& theta, MatrixX& Y, std::vector<MatrixX>& dY) {
  Y.resize(n_samples_, std::max(n_outputs_, 0));
  dY.assign(n_parameters_, MatrixX::Zero(n_samples_, std::max(n_outputs_, 0)));
  MatrixX Yr;
  std::vector<MatrixX> dYr;
  for (Record& r : records_) {
    if (!r.simulator->sensitivities(gather(r, theta), Yr, dYr)) return false;
    Y.middleRows(r.first_row, Yr.rows()) = Yr;
    // A parameter may appear more than once in a record: sensitivities add up.
    for (size_t i = 0; i < r.theta_index.size(); ++i)
      dY[r.theta_index[i]].middleRows(r.first_row, Yr.rows()) += dYr[i];
  }
  return true;
}

}  // namespace alexcore
