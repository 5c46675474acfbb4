#pragma once
// A sparse LDL' factor (CHOLMOD, simplicial, AMD ordering) of a symmetric
// positive definite matrix A in which coordinates can be held: a held
// coordinate's row and column are decoupled from the rest, so solving gives
// the solution of the free coordinates' own system A_ff x_f = b_f. Holding
// or freeing one coordinate updates the factor (cholmod_rowdel and
// cholmod_rowadd, about 20 us on the caterpillar) instead of computing it
// again (about 3 ms); many changes at once refactor. Used by the FEM body
// (fem_body.cc), whose ground contact holds and frees nodes inside a step.
// Deterministic: the same sequence of masks gives the same factor.

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>

namespace softlab {

class HeldFactor {
 public:
  /// Factors `a` (symmetric, both triangles stored) with every coordinate free.
  explicit HeldFactor(const Eigen::SparseMatrix<double>& a);
  ~HeldFactor();
  HeldFactor(const HeldFactor&) = delete;
  HeldFactor& operator=(const HeldFactor&) = delete;

  /// Holds the coordinates whose `free` entry is 0 and frees the others.
  void SetFree(const Eigen::VectorXd& free);
  /// The same, with `extra[j]` added to the diagonal of each free coordinate
  /// j (a changed entry is a hold and a free of that coordinate).
  void SetFree(const Eigen::VectorXd& free, const Eigen::VectorXd& extra);
  /// The solution x of A_ff x_f = b_f, with x = 0 at held coordinates.
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) const;
  /// The same for each column of `b`, in one pass over the factor (several
  /// columns cost much less than as many single solves).
  Eigen::MatrixXd Solve(const Eigen::MatrixXd& b) const;

  long updates() const { return updates_; }            // coordinates held or freed one at a time
  long factorizations() const { return factorizations_; }  // full numeric factorizations

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  long updates_{0}, factorizations_{0};
};

}  // namespace softlab
