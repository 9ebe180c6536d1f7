// Several records fitted at once: stacks the records' simulators row-wise.
// Each record's parameter vector is gathered from the stacked theta by index,
// so parameters can be shared (same index in every record) or per record
// (initial states, biases: an index of its own).
#pragma once

#include <memory>
#include <vector>

#include "alexcore/estimation/output_simulator.hpp"

namespace alexcore {

class StackedSimulator : public OutputSimulator {
 public:
  explicit StackedSimulator(int n_parameters);
  // theta_index[i] = index in the stacked theta of the record's parameter i.
  void add_record(std::shared_ptr<OutputSimulator> simulator, std::vector<int> theta_index);

  int n_parameters() const override { return n_parameters_; }
  int n_samples() const override { return n_samples_; }
  int n_outputs() const override { return n_outputs_; }
  int n_records() const { return static_cast<int>(records_.size()); }
  int first_sample(int record) const { return records_.at(record).first_row; }
  int record_samples(int record) const { return records_.at(record).simulator->n_samples(); }

  void simulate(const VectorX& theta, MatrixX& Y) override;
  std::unique_ptr<OutputSimulator> clone() const override;
  bool sensitivities(const VectorX& theta, MatrixX& Y, std::vector<MatrixX>& dY) override;

 private:
  struct Record {
    std::shared_ptr<OutputSimulator> simulator;
    std::vector<int> theta_index;
    int first_row = 0;
  };
  VectorX gather(const Record& record, const VectorX& theta) const;

  int n_parameters_ = 0, n_samples_ = 0, n_outputs_ = -1;
  std::vector<Record> records_;
};

}  // namespace alexcore
