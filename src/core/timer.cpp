#include "bplbm/core/timer.hpp"

namespace bplbm::core {

int StageTimers::stage(const std::string& name) {
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] == name) return static_cast<int>(i);
  }
  names_.push_back(name);
  seconds_.push_back(0.0);
  started_.push_back(0.0);
  return static_cast<int>(names_.size() - 1);
}

std::vector<double> StageTimers::max_over(MPI_Comm comm) const {
  std::vector<double> result(seconds_.size(), 0.0);
  MPI_Allreduce(seconds_.data(), result.data(), static_cast<int>(seconds_.size()), MPI_DOUBLE, MPI_MAX, comm);
  return result;
}

std::vector<double> StageTimers::min_over(MPI_Comm comm) const {
  std::vector<double> result(seconds_.size(), 0.0);
  MPI_Allreduce(seconds_.data(), result.data(), static_cast<int>(seconds_.size()), MPI_DOUBLE, MPI_MIN, comm);
  return result;
}

}  // namespace bplbm::core
