#include "softlab/sim/held_factor.h"

#include <cholmod.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace softlab {
namespace {

// Past this many changed coordinates one numeric factorization is cheaper
// than updating row by row (measured on the caterpillar: 0.017 ms a row,
// 2.9 ms a factorization).
constexpr int kMostUpdates = 150;
// Row updates between factorizations from scratch, so rounding cannot build
// up (50 x 21 updates moved a solve by 2e-13, measured).
constexpr long kUpdatesPerRefresh = 20000;

}  // namespace

struct HeldFactor::Impl {
  mutable cholmod_common common;  // CHOLMOD's settings, status and workspace
  Eigen::SparseMatrix<double> a;      // both triangles, column-major
  cholmod_factor* symbolic{nullptr};  // the ordering and pattern of A's factor
  cholmod_factor* factor{nullptr};
  std::vector<int> permuted;          // permuted[j]: where coordinate j sits in the factor
  Eigen::VectorXd free;
  Eigen::VectorXd extra;              // added to the diagonal of each free coordinate
  long since_refresh{0};
  // cholmod_solve2's reused workspace, one for single right-hand sides and
  // one for blocks, so neither is reallocated when the other is used.
  struct Workspace {
    cholmod_dense *x{nullptr}, *y{nullptr}, *e{nullptr}, *b{nullptr};
  };
  mutable Workspace single, block;

  void Release(Workspace* s) {
    for (cholmod_dense** d : {&s->x, &s->y, &s->e, &s->b}) cholmod_free_dense(d, &common);
  }

  // The solution of A_ff X_f = B_f column by column, 0 at held rows; CHOLMOD
  // solves several columns in one pass over the factor.
  template <typename Matrix>
  Matrix SolveInto(const Matrix& rhs, Workspace* s) const {
    const int n = static_cast<int>(a.rows()), k = static_cast<int>(rhs.cols());
    Matrix out(n, k);
    if (k == 0) return out;
    if (s->b != nullptr && static_cast<int>(s->b->ncol) != k) cholmod_free_dense(&s->b, &common);
    if (s->b == nullptr) s->b = cholmod_allocate_dense(n, k, n, CHOLMOD_REAL, &common);
    Check(s->b != nullptr, "allocate");
    double* b = static_cast<double*>(s->b->x);
    for (int c = 0; c < k; ++c) {
      for (int j = 0; j < n; ++j) b[j + n * c] = free[j] != 0.0 ? rhs(j, c) : 0.0;
    }
    Check(cholmod_solve2(CHOLMOD_A, factor, s->b, nullptr, &s->x, nullptr, &s->y, &s->e, &common), "solve");
    const double* x = static_cast<const double*>(s->x->x);
    const int ld = static_cast<int>(s->x->d);
    for (int c = 0; c < k; ++c) {
      for (int j = 0; j < n; ++j) out(j, c) = free[j] != 0.0 ? x[j + ld * c] : 0.0;
    }
    return out;
  }

  void Check(bool ok, const char* what) const {
    if (!ok || common.status < CHOLMOD_OK) {
      throw std::runtime_error(std::string("held factor: CHOLMOD ") + what + " failed (status " +
                               std::to_string(common.status) + ")");
    }
  }

  // The upper triangle of A with the held rows and columns decoupled, in
  // A's own pattern (zeros kept), so the symbolic factor fits.
  cholmod_sparse* Masked() {
    const int n = static_cast<int>(a.rows());
    cholmod_sparse* m = cholmod_allocate_sparse(n, n, a.nonZeros(), 1, 1, 1, CHOLMOD_REAL, &common);
    Check(m != nullptr, "allocate");
    int* p = static_cast<int*>(m->p);
    int* i = static_cast<int*>(m->i);
    double* v = static_cast<double*>(m->x);
    int k = 0;
    for (int col = 0; col < n; ++col) {
      p[col] = k;
      for (Eigen::SparseMatrix<double>::InnerIterator it(a, col); it; ++it) {
        if (it.row() > col) continue;
        i[k] = static_cast<int>(it.row());
        v[k] = (it.row() == col || (free[it.row()] != 0.0 && free[col] != 0.0)) ? it.value() : 0.0;
        if (it.row() == col && free[col] != 0.0) v[k] += extra[col];
        ++k;
      }
    }
    p[n] = k;
    return m;
  }

  void Factorize() {
    cholmod_sparse* m = Masked();
    if (factor != nullptr) cholmod_free_factor(&factor, &common);
    factor = cholmod_copy_factor(symbolic, &common);
    const bool ok = factor != nullptr && cholmod_factorize(m, factor, &common);
    cholmod_free_sparse(&m, &common);
    Check(ok && common.status == CHOLMOD_OK, "factorize");
    since_refresh = 0;
  }

  // Coordinate j's column of the matrix to factor, free couplings only, in
  // the factor's order.
  void Free(int j) {
    const int n = static_cast<int>(a.rows());
    cholmod_sparse* r = cholmod_allocate_sparse(n, 1, a.col(j).nonZeros(), 0, 1, 0, CHOLMOD_REAL, &common);
    Check(r != nullptr, "allocate");
    int* i = static_cast<int*>(r->i);
    double* v = static_cast<double*>(r->x);
    int k = 0;
    for (Eigen::SparseMatrix<double>::InnerIterator it(a, j); it; ++it) {
      if (it.row() != j && free[it.row()] == 0.0) continue;
      i[k] = permuted[it.row()];
      v[k] = it.value() + (it.row() == j ? extra[j] : 0.0);
      ++k;
    }
    static_cast<int*>(r->p)[0] = 0;
    static_cast<int*>(r->p)[1] = k;
    const bool ok = cholmod_rowadd(permuted[j], r, factor, &common);
    cholmod_free_sparse(&r, &common);
    Check(ok, "rowadd");
  }

  void Hold(int j) { Check(cholmod_rowdel(permuted[j], nullptr, factor, &common), "rowdel"); }
};

HeldFactor::HeldFactor(const Eigen::SparseMatrix<double>& a) : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  cholmod_start(&w.common);
  w.common.supernodal = CHOLMOD_SIMPLICIAL;  // row updates need simplicial LDL'; faster here too
  w.common.final_ll = 0;
  w.common.nmethods = 1;
  w.common.method[0].ordering = CHOLMOD_AMD;
  w.common.postorder = 1;
  w.common.print = 0;
  w.a = a;
  w.a.makeCompressed();
  w.free = Eigen::VectorXd::Ones(a.rows());
  w.extra = Eigen::VectorXd::Zero(a.rows());
  cholmod_sparse* m = w.Masked();
  w.symbolic = cholmod_analyze(m, &w.common);
  cholmod_free_sparse(&m, &w.common);
  w.Check(w.symbolic != nullptr, "analyze");
  w.permuted.resize(a.rows());
  const int* perm = static_cast<const int*>(w.symbolic->Perm);
  for (int k = 0; k < static_cast<int>(a.rows()); ++k) w.permuted[perm[k]] = k;
  w.Factorize();
  ++factorizations_;
}

HeldFactor::~HeldFactor() {
  Impl& w = *impl_;
  cholmod_free_factor(&w.factor, &w.common);
  cholmod_free_factor(&w.symbolic, &w.common);
  w.Release(&w.single);
  w.Release(&w.block);
  cholmod_finish(&w.common);
}

void HeldFactor::SetFree(const Eigen::VectorXd& free) { SetFree(free, impl_->extra); }

void HeldFactor::SetFree(const Eigen::VectorXd& free, const Eigen::VectorXd& extra) {
  Impl& w = *impl_;
  const int n = static_cast<int>(w.a.rows());
  // A free coordinate whose diagonal changes is held and freed again.
  auto changed = [&](int j) { return free[j] != 0.0 && w.free[j] != 0.0 && extra[j] != w.extra[j]; };
  int changes = 0;
  for (int j = 0; j < n; ++j) changes += ((free[j] != 0.0) != (w.free[j] != 0.0)) + 2 * changed(j);
  if (changes == 0) {
    w.extra = extra;
    return;
  }

  if (changes > kMostUpdates || w.since_refresh + changes > kUpdatesPerRefresh) {
    w.free = free;
    w.extra = extra;
    w.Factorize();
    ++factorizations_;
    return;
  }
  // Holds first, so a freed coordinate's column couples only to free ones.
  for (int j = 0; j < n; ++j) {
    if ((free[j] == 0.0 && w.free[j] != 0.0) || changed(j)) {
      w.free[j] = 0.0;
      w.Hold(j);
    }
  }
  w.extra = extra;
  for (int j = 0; j < n; ++j) {
    if (free[j] != 0.0 && w.free[j] == 0.0) {
      w.free[j] = 1.0;
      w.Free(j);
    }
  }
  w.since_refresh += changes;
  updates_ += changes;
}

Eigen::VectorXd HeldFactor::Solve(const Eigen::VectorXd& rhs) const {
  return impl_->SolveInto(rhs, &impl_->single);
}

Eigen::MatrixXd HeldFactor::Solve(const Eigen::MatrixXd& rhs) const {
  return impl_->SolveInto(rhs, &impl_->block);
}

}  // namespace softlab
