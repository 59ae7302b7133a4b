// anderson.cpp: acceleration of the NSGS fixed-point map (see anderson.h),
// and the two hooks World::nsgs calls (start of a step, after a sweep).
#include "anderson.h"

#include <Eigen/Cholesky>
#include <cmath>

#include "world.h"

namespace rcd {

void SweepAccelerator::begin(int m, int n_rows, int n_vel, const double* w3, const double* x0) {
    momentum_ = m == 0;
    cols_ = momentum_ ? 2 : m + 1;
    n_ = 2 * n_rows;
    nv_ = n_vel;
    l_.resize(3 * n_rows);
    for (int c = 0; c < n_rows; ++c) {
        // W_cc = [[a, b], [b, d]] = L L^T; L^T r = (l11 rn + l12 rt, l22 rt)
        const double a = w3[3 * c], b = w3[3 * c + 1], d = w3[3 * c + 2];
        const double l11 = std::sqrt(a > 0.0 ? a : 0.0);
        const double l12 = l11 > 0.0 ? b / l11 : 0.0;
        const double s = d - l12 * l12;
        l_[3 * c] = l11;
        l_[3 * c + 1] = l12;
        l_[3 * c + 2] = std::sqrt(s > 0.0 ? s : 0.0);
    }
    x_ = Eigen::Map<const Eigen::VectorXd>(x0, n_);
    x_col_ = -1;
    v_.resize(nv_);
    if (G_.rows() != n_ || G_.cols() != cols_) {
        G_.resize(n_, cols_);
        Fs_.resize(n_, cols_);
    }
    if (V_.rows() != nv_ || V_.cols() != cols_) V_.resize(nv_, cols_);
    K_.resize(cols_, cols_);
    mixed = 0;
    restarts = 0;
    count_ = 0;
    head_ = 0;
    since_ = 0;
    best_ = INFINITY;
    mom_.begin();
}

void SweepAccelerator::restart() {
    ++restarts;
    count_ = 1;
    since_ = 1;
}

bool SweepAccelerator::next() {
    const int k = head_;
    // the sweep's residual in the norm of the Quad test: Fs = L^T (G(x) - x)
    {
        const double* g = G_.col(k).data();
        double* f = Fs_.col(k).data();
        const double* x = x_col_ >= 0 ? G_.col(x_col_).data() : x_.data();
        const int nr = n_ / 2;
        for (int c = 0; c < nr; ++c) {
            const double dn = g[2 * c] - x[2 * c], dt = g[2 * c + 1] - x[2 * c + 1];
            f[2 * c] = l_[3 * c] * dn + l_[3 * c + 1] * dt;
            f[2 * c + 1] = l_[3 * c + 2] * dt;
        }
    }
    if (count_ < cols_) ++count_;
    ++since_;
    // inner products with the ring's valid columns (momentum: the norm only)
    const int n_dots = momentum_ ? 1 : count_;
    for (int i = 0; i < n_dots; ++i) {
        const int j = (k - i + cols_) % cols_;
        K_(j, k) = K_(k, j) = Fs_.col(j).dot(Fs_.col(k));
    }
    const double fn = std::sqrt(K_(k, k));
    head_ = (k + 1) % cols_;  // the next sweep's column
    if (momentum_) {
        // the fused path's restart rule and beta sequence (one copy: FusedMomentum)
        const double beta = mom_.next(fn);
        if (beta == 0.0) {
            x_col_ = k;  // the next sweep starts from this one's output
            return false;
        }
        const int i1 = (k - 1 + cols_) % cols_;
        x_ = (1.0 + beta) * G_.col(k) - beta * G_.col(i1);
        v_ = (1.0 + beta) * V_.col(k) - beta * V_.col(i1);
        x_col_ = -1;
        ++mixed;
        return true;
    }
    bool fresh = false;
    if (!(fn <= kAndersonGrowth * best_) && std::isfinite(best_)) {
        restart();  // the residual grew: forget the history
        best_ = fn;
        fresh = true;
    }
    if (fn < best_) best_ = fn;
    if (fresh || count_ < 2 || since_ <= kWarmup) {
        x_col_ = k;  // the next sweep starts from this one's output
        return false;
    }
    // Anderson: normal equations of the least squares in the differences
    // D_i = Fs_k - Fs_i, formed from K
    const int p = count_ - 1;
    int idx[64];
    for (int a = 0; a < p; ++a) idx[a] = (k - 1 - a + cols_) % cols_;
    Eigen::MatrixXd A(p, p);
    Eigen::VectorXd rhs(p);
    for (int a = 0; a < p; ++a) {
        const int i = idx[a];
        rhs[a] = K_(k, k) - K_(i, k);
        for (int b = 0; b <= a; ++b) {
            const int j = idx[b];
            A(a, b) = A(b, a) = K_(k, k) - K_(i, k) - K_(k, j) + K_(i, j);
        }
    }
    A.diagonal().array() += kRegularisation * A.diagonal().maxCoeff() + 1e-300;
    const Eigen::VectorXd gamma = A.ldlt().solve(rhs);
    if (!gamma.allFinite() || gamma.lpNorm<Eigen::Infinity>() > kMaxGamma) {
        restart();
        x_col_ = k;
        return false;
    }
    // x = G_k - sum gamma_i (G_k - G_i) = (1 - sum gamma) G_k + sum gamma_i G_i; v the same
    const double ak = 1.0 - gamma.sum();
    x_ = ak * G_.col(k);
    v_ = ak * V_.col(k);
    for (int a = 0; a < p; ++a) {
        x_.noalias() += gamma[a] * G_.col(idx[a]);
        v_.noalias() += gamma[a] * V_.col(idx[a]);
    }
    x_col_ = -1;
    ++mixed;
    return true;
}

double FusedMomentum::next(double fn) {
    if (count < 2) ++count;
    ++since;
    bool fresh = false;
    if (!(fn <= SweepAccelerator::kMomentumGrowth * best) && std::isfinite(best)) {
        count = 1;  // the residual grew: restart the sequence
        since = 1;
        best = fn;
        fresh = true;
    }
    if (fn < best) best = fn;
    if (fresh || count < 2 || since <= SweepAccelerator::kWarmup) return 0.0;
    return double(since - 1) / double(since + 2);
}

// ---- the hooks of World::nsgs ---------------------------------------------

void World::accel_begin() {
    if (fused_momentum()) {
        mom.begin();
        mom_prev.resize(2 * hot.size() + 3 * state.size());  // rows, then bodies
        return;
    }
    const int nc = static_cast<int>(hot.size());
    accel_buf.resize(5 * static_cast<size_t>(nc));
    double* x0 = accel_buf.data();
    double* w3 = x0 + 2 * static_cast<size_t>(nc);
    for (int i = 0; i < nc; ++i) {
        x0[2 * i] = hot[i].rn;
        x0[2 * i + 1] = hot[i].rt;
        w3[3 * i] = hot[i].wnn;
        w3[3 * i + 1] = hot[i].wnt;
        w3[3 * i + 2] = hot[i].wtt;
    }
    accel.begin(cfg.acceleration == RCD_ACCEL_MOMENTUM ? 0 : cfg.anderson_memory, nc, 3 * static_cast<int>(state.size()), w3, x0);
}

void World::accel_after_sweep(double num) {
    const int nc = static_cast<int>(hot.size());
    const int nb = static_cast<int>(state.size());
    if (fused_momentum()) {
        // x = (1 + beta) G_k - beta G_{k-1}, element by element as SweepAccelerator's mix, with
        // the sweep's output kept as G_{k-1} of the next one (beta = 0: no mixing, output kept):
        // here for the bodies' velocities, and for the rows' impulses by the next sweep as it
        // visits each row (sweep_rows, step_solve.cpp: one walk over the rows fewer)
        const double beta = mom.next(std::sqrt(num)), a = 1.0 + beta;
        mom_beta = beta;
        double* p = mom_prev.data() + 2 * static_cast<size_t>(nc);
        for (int i = 0; i < nb; ++i, p += 3) {
            BodyState& s = state[i];
            const double vx = s.v.x(), vy = s.v.y(), w = s.w;
            if (beta != 0.0) {
                s.v.x() = a * vx - beta * p[0];
                s.v.y() = a * vy - beta * p[1];
                s.w = a * w - beta * p[2];
            }
            p[0] = vx;
            p[1] = vy;
            p[2] = w;
        }
        return;
    }
    double* g = accel.slot();
    double* v = accel.vslot();
    for (int i = 0; i < nc; ++i) {
        g[2 * i] = hot[i].rn;
        g[2 * i + 1] = hot[i].rt;
    }
    for (int i = 0; i < nb; ++i) {
        v[3 * i] = state[i].v.x();
        v[3 * i + 1] = state[i].v.y();
        v[3 * i + 2] = state[i].w;
    }
    if (!accel.next()) return;  // the next sweep starts from this sweep's output
    const double* x = accel.x();
    const double* vx = accel.v();
    for (int i = 0; i < nc; ++i) {
        hot[i].rn = x[2 * i];
        hot[i].rt = x[2 * i + 1];
    }
    for (int i = 0; i < nb; ++i) {
        state[i].v.x() = vx[3 * i];
        state[i].v.y() = vx[3 * i + 1];
        state[i].w = vx[3 * i + 2];
    }
}

}  // namespace rcd
