// The held factor (sim/held_factor.h) against a dense solve of the free
// coordinates' own system, after sequences of holds, releases and changes of
// added diagonals taken one row at a time and all at once, for single
// right-hand sides and blocks.

#include "softlab/sim/held_factor.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <vector>

namespace softlab {
namespace {

// A solve agrees with the dense reference to rounding.
constexpr double kSolveTolerance = 1e-10;

// A 3D grid Laplacian with 3 coordinates a node, coupled, plus a mass term:
// symmetric positive definite with the fill of a mesh.
Eigen::SparseMatrix<double> GridMatrix(int side) {
  const int nodes = side * side * side, n = 3 * nodes;
  auto index = [&](int i, int j, int k) { return (i * side + j) * side + k; };
  std::vector<Eigen::Triplet<double>> entries;
  for (int c = 0; c < n; ++c) entries.emplace_back(c, c, 0.5);
  for (int i = 0; i < side; ++i) {
    for (int j = 0; j < side; ++j) {
      for (int k = 0; k < side; ++k) {
        const int a = index(i, j, k);
        const int neighbours[3] = {i + 1 < side ? index(i + 1, j, k) : -1, j + 1 < side ? index(i, j + 1, k) : -1,
                                   k + 1 < side ? index(i, j, k + 1) : -1};
        for (int b : neighbours) {
          if (b < 0) continue;
          // An edge spring 1 along every axis and 0.3 between axes.
          for (int r = 0; r < 3; ++r) {
            for (int s = 0; s < 3; ++s) {
              const double w = r == s ? 1.0 : 0.3;
              entries.emplace_back(3 * a + r, 3 * a + s, w);
              entries.emplace_back(3 * b + r, 3 * b + s, w);
              entries.emplace_back(3 * a + r, 3 * b + s, -w);
              entries.emplace_back(3 * b + r, 3 * a + s, -w);
            }
          }
        }
      }
    }
  }
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(entries.begin(), entries.end());
  return a;
}

// x_f = A_ff^-1 b_f, 0 at held coordinates.
Eigen::VectorXd DenseSolve(const Eigen::SparseMatrix<double>& a, const Eigen::VectorXd& free,
                           const Eigen::VectorXd& b) {
  std::vector<int> f;
  for (int i = 0; i < free.size(); ++i) {
    if (free[i] != 0.0) f.push_back(i);
  }
  const Eigen::MatrixXd dense(a);
  Eigen::MatrixXd aff(f.size(), f.size());
  Eigen::VectorXd bf(f.size());
  for (size_t i = 0; i < f.size(); ++i) {
    bf[i] = b[f[i]];
    for (size_t j = 0; j < f.size(); ++j) aff(i, j) = dense(f[i], f[j]);
  }
  const Eigen::VectorXd xf = aff.llt().solve(bf);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(free.size());
  for (size_t i = 0; i < f.size(); ++i) x[f[i]] = xf[i];
  return x;
}

TEST(HeldFactorTest, SolvesTheFreeSystemAfterHoldsAndReleases) {
  const Eigen::SparseMatrix<double> a = GridMatrix(5);  // 375 coordinates
  const int n = static_cast<int>(a.rows());
  HeldFactor factor(a);
  std::mt19937 random(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::VectorXd free = Eigen::VectorXd::Ones(n), b(n);
  for (int round = 0; round < 40; ++round) {
    // Mostly a few coordinates change (row updates); every tenth round about
    // half of them (one factorization).
    const int changes = round % 10 == 9 ? 2 * n / 3 : 1 + round % 7;
    for (int c = 0; c < changes; ++c) {
      const int j = static_cast<int>(random() % n);
      free[j] = free[j] != 0.0 ? 0.0 : 1.0;
    }
    factor.SetFree(free);
    for (int i = 0; i < n; ++i) b[i] = uniform(random);
    const Eigen::VectorXd x = factor.Solve(b), reference = DenseSolve(a, free, b);
    EXPECT_LT((x - reference).norm(), kSolveTolerance * reference.norm()) << "round " << round;
  }
  EXPECT_GT(factor.updates(), 0);
  EXPECT_GT(factor.factorizations(), 1);
}

TEST(HeldFactorTest, AddedDiagonalsAreSolvedWithTheHolds) {
  const Eigen::SparseMatrix<double> a = GridMatrix(5);
  const int n = static_cast<int>(a.rows());
  HeldFactor factor(a);
  std::mt19937 random(11);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::VectorXd free = Eigen::VectorXd::Ones(n), extra = Eigen::VectorXd::Zero(n), b(n);
  for (int round = 0; round < 30; ++round) {
    // A few holds and diagonal changes (row updates); every tenth round
    // many diagonal changes (one factorization).
    const int changes = round % 10 == 9 ? n / 2 : 1 + round % 5;
    for (int c = 0; c < changes; ++c) {
      const int j = static_cast<int>(random() % n);
      if (c % 3 == 0) {
        free[j] = free[j] != 0.0 ? 0.0 : 1.0;
      } else {
        extra[j] = extra[j] != 0.0 ? 0.0 : 2.0 + uniform(random);
      }
    }
    factor.SetFree(free, extra);
    for (int i = 0; i < n; ++i) b[i] = uniform(random);
    Eigen::SparseMatrix<double> with = a;
    for (int i = 0; i < n; ++i) with.coeffRef(i, i) += extra[i];
    const Eigen::VectorXd x = factor.Solve(b), reference = DenseSolve(with, free, b);
    EXPECT_LT((x - reference).norm(), kSolveTolerance * reference.norm()) << "round " << round;
  }
  // The mask alone keeps the diagonals.
  factor.SetFree(free);
  Eigen::SparseMatrix<double> with = a;
  for (int i = 0; i < n; ++i) with.coeffRef(i, i) += extra[i];
  b.setOnes();
  EXPECT_LT((factor.Solve(b) - DenseSolve(with, free, b)).norm(), kSolveTolerance * DenseSolve(with, free, b).norm());
}

TEST(HeldFactorTest, BlockSolvesMatchTheDenseSolveColumnByColumn) {
  const Eigen::SparseMatrix<double> a = GridMatrix(5);
  const int n = static_cast<int>(a.rows());
  HeldFactor factor(a);
  std::mt19937 random(13);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::VectorXd free = Eigen::VectorXd::Ones(n);
  // Blocks of changing widths between single solves, holds changing between
  // them, so neither kind's reused workspace can be left the wrong size.
  for (int round = 0; round < 12; ++round) {
    for (int c = 0; c < 1 + round % 4; ++c) free[random() % n] = round % 2;
    factor.SetFree(free);
    const int columns = round % 6;  // 0 (an empty block) to 5
    Eigen::MatrixXd b(n, columns);
    for (int i = 0; i < b.size(); ++i) b.data()[i] = uniform(random);
    const Eigen::MatrixXd x = factor.Solve(b);
    ASSERT_EQ(x.rows(), n);
    ASSERT_EQ(x.cols(), columns);
    for (int c = 0; c < columns; ++c) {
      const Eigen::VectorXd reference = DenseSolve(a, free, b.col(c));
      EXPECT_LT((x.col(c) - reference).norm(), kSolveTolerance * reference.norm()) << "round " << round;
    }
    const Eigen::VectorXd single = Eigen::VectorXd::Ones(n);
    const Eigen::VectorXd reference = DenseSolve(a, free, single);
    EXPECT_LT((factor.Solve(single) - reference).norm(), kSolveTolerance * reference.norm()) << "round " << round;
  }
}

TEST(HeldFactorTest, SameMasksGiveBitIdenticalSolves) {
  const Eigen::SparseMatrix<double> a = GridMatrix(4);
  const int n = static_cast<int>(a.rows());
  HeldFactor one(a), two(a);
  Eigen::VectorXd free = Eigen::VectorXd::Ones(n), b = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0);
  for (int j = 0; j < n; j += 5) {
    free[j] = 0.0;
    one.SetFree(free);
    two.SetFree(free);
  }
  EXPECT_EQ(one.Solve(b), two.Solve(b));
}

}  // namespace
}  // namespace softlab
