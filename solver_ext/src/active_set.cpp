// active_set.cpp: the step's contact problem on the global (velocity) form,
// solved by a semismooth Newton (primal–dual active-set) method.
//
// Derivation
// ----------
// Unknowns: the velocity change z = v+ - v_free in the bodies' own dofs
// (3 for a free body, 1 for a force-driven platen, none for fixed and
// velocity-driven bodies), with the diagonal mass M in those dofs. Every
// contact gives two scalar rows (normal, tangent) with Jacobian g_r, so that
// u_r = u0_r + g_r.z (u0_r: the row's velocity at v_free). The law of every
// row (solver.cpp, local_law.h) is, for a given friction bound T,
//
//     r_r in [lo_r, hi_r]   (normal: [-A, inf); tangent: [-T, T]),
//     u_r = b_r where lo_r < r_r < hi_r, u_r >= b_r at lo_r, u_r <= b_r at hi_r.
//
// A tiny compliance eps_r on the rows (u_r - b_r = -eps_r r_r inside the
// bounds) makes the impulses a function of the velocities,
//
//     r_r(z) = clamp((b_r - u_r(z)) / eps_r, lo_r, hi_r),
//
// and the step's problem the stationarity M z = sum_r g_r r_r(z) of the
// strictly convex, piecewise quadratic, C^1 function
//
//     Phi(z) = 1/2 z.M z + sum_r psi_r(u_r(z)),
//     psi_r(u) = r (b - u) - eps r^2 / 2  with r = r_r(u)
//
// (psi_r is the Moreau envelope of the support function of [lo, hi]; its
// derivative is -r_r). Phi has one minimiser: the regularised problem has a
// unique solution, whatever the hyperstatic degree of the assembly. As
// eps -> 0 it tends to the solution of the rigid problem whose impulses have
// the least eps-weighted norm sum r^2 eps_r (the selection rule, docs/solver.md).
//
// Primal-dual active set (semismooth Newton on the natural map): each row is
// either inside its bounds (then u_r - b_r = -eps_r r_r, and its impulse is
// eliminated: r_r = (b_r - u_r) / eps_r) or at a bound (r_r = lo_r or hi_r).
// For a given set the velocities solve
//
//     K z = sum_{B} g_r r_r + sum_{A} g_r (b_r - u0_r) / eps_r,
//     K = M + sum_{A} g_r g_r^T / eps_r
//
// (sparse SPD, one 3x3 block per body and per touching pair); the new set is
// read from the test  lo < r + rho (b - u - eps r) < hi  (rho = 1 / w_rr); the
// method stops when the set holds (the iterate is then the minimiser of Phi to
// round-off) or the natural-map residual max_r |r_r - clamp(y_r, lo_r, hi_r)| is
// below 1e-10 of the largest impulse. K is factorised by Eigen's
// SimplicialLDLT; its symbolic analysis (AMD ordering) is kept for as long as
// the contacts' body pairs hold (every row is in the pattern, active or not);
// when only bound rows' impulses move (a friction bound), the factorisation
// is reused. The start is the warm start's impulses and the last step's set.
// Without a globalisation the method can cycle: after max_iterations the
// caller finishes the step with NSGS from the iterate (counted as a fallback).
//
// Friction bounds depending on r_n (Coulomb, Mohr–Coulomb) follow the normal
// impulse of the current iterate (a Tresca fixed point inside the iteration);
// a sliding row's impulse follows its bound.
//
// eps_r = kappa (w_nn + w_tt) / 2 with the contact's Delassus diagonal: kappa
// is the compliance relative to the rigid response of the contact, so a row
// at impulse r is violated by eps_r r in velocity, kappa times the velocity
// its own impulse makes; the default kappa = 1e-8 (docs/solver.md).
#include "active_set.h"

#include <algorithm>
#include <cmath>

namespace rcd {

namespace {

constexpr double kInf = 1e300;

inline double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

// add the row's entries for one body (sign s: -1 for body a, +1 for b)
void add_body(const BodyDofs& d, double s, const Vec2& dir, double cr, int& nd, int* dof, double* g) {
    if (d.n == 3) {
        dof[nd] = d.first;
        g[nd++] = s * dir.x();
        dof[nd] = d.first + 1;
        g[nd++] = s * dir.y();
        dof[nd] = d.first + 2;
        g[nd++] = s * cr;
    } else if (d.n == 1) {
        dof[nd] = d.first;
        g[nd++] = s * dir.dot(d.dir);
    }
}

}  // namespace

bool ActiveSetSolver::factor(int n_dofs, const std::vector<double>& mass) {
    trip_.clear();
    for (int i = 0; i < n_dofs; ++i) trip_.emplace_back(i, i, mass[i]);
    for (size_t k = 0; k < rows_.size(); ++k) {
        const Row& w = rows_[k];
        // every row enters the pattern; only interior rows carry values
        const double f = set_[k] == 0 && w.eps > 0.0 ? 1.0 / w.eps : 0.0;
        for (int i = 0; i < w.nd; ++i)
            for (int j = 0; j < w.nd; ++j)
                if (w.dof[i] >= w.dof[j]) trip_.emplace_back(w.dof[i], w.dof[j], f * w.g[i] * w.g[j]);
    }
    K_.resize(n_dofs, n_dofs);
    K_.setFromTriplets(trip_.begin(), trip_.end());
    K_.makeCompressed();
    const int nnz = static_cast<int>(K_.nonZeros());
    const bool same = analyzed_ && static_cast<int>(pattern_outer_.size()) == n_dofs + 1 &&
                      static_cast<int>(pattern_inner_.size()) == nnz &&
                      std::equal(pattern_outer_.begin(), pattern_outer_.end(), K_.outerIndexPtr()) &&
                      std::equal(pattern_inner_.begin(), pattern_inner_.end(), K_.innerIndexPtr());
    if (!ldlt_) ldlt_ = std::make_unique<Eigen::SimplicialLDLT<SpMat, Eigen::Lower>>();
    if (!same) {
        ldlt_->analyzePattern(K_);
        pattern_outer_.assign(K_.outerIndexPtr(), K_.outerIndexPtr() + n_dofs + 1);
        pattern_inner_.assign(K_.innerIndexPtr(), K_.innerIndexPtr() + nnz);
        analyzed_ = true;
    }
    ldlt_->factorize(K_);
    return ldlt_->info() == Eigen::Success;
}

ActiveSetResult ActiveSetSolver::solve(std::vector<Contact>& contacts, const std::vector<BodyDofs>& dofs,
                                       int n_dofs, const std::vector<BodyState>& free_state,
                                       std::vector<BodyState>& state, double h, double compliance,
                                       int max_iter) {
    ActiveSetResult res;
    const int nc = static_cast<int>(contacts.size());
    if (nc == 0) {  // nothing to solve
        res.converged = true;
        return res;
    }
    // the dofs' masses and the start z = v - v_free (the warm start)
    std::vector<double> mass(n_dofs, 0.0);
    z_.assign(n_dofs, 0.0);
    for (size_t i = 0; i < dofs.size(); ++i) {
        const BodyDofs& d = dofs[i];
        const Vec2 dv = state[i].v - free_state[i].v;
        if (d.n == 3) {
            mass[d.first] = mass[d.first + 1] = d.mass;
            mass[d.first + 2] = d.inertia;
            z_[d.first] = dv.x();
            z_[d.first + 1] = dv.y();
            z_[d.first + 2] = state[i].w - free_state[i].w;
        } else if (d.n == 1) {
            mass[d.first] = d.mass;
            z_[d.first] = dv.dot(d.dir);
        }
    }
    rows_.resize(2 * static_cast<size_t>(nc));
    for (int k = 0; k < nc; ++k) {
        const Contact& c = contacts[k];
        // eps = 0 (W_cc = 0, no dofs) only for a bond between a fixed body and a velocity-driven
        // platen: its u = u0 is prescribed and its law's bounds alone decide it (the w.eps <= 0
        // branches below); a valid scene while the bond is at a limit (in tension or shear)
        const double eps = compliance * 0.5 * (c.wnn + c.wtt);
        double u0[2];  // (un, ut) at v_free
        rel_vel(free_state.data(), c, u0[0], u0[1]);
        for (int m = 0; m < 2; ++m) {
            Row& w = rows_[2 * k + m];
            const bool normal = m == 0;
            w.nd = 0;
            const Vec2& dir = normal ? c.n : c.t;
            add_body(dofs[c.a], -1.0, dir, normal ? c.cna : c.cta, w.nd, w.dof, w.g);
            add_body(dofs[c.b], 1.0, dir, normal ? c.cnb : c.ctb, w.nd, w.dof, w.g);
            w.u0 = u0[m];
            w.b = normal ? c.bn : c.bt;
            w.eps = eps;
            w.rho = 1.0 / (normal ? c.wnn : c.wtt);
            if (normal) {
                w.lo = -c.A;
                w.hi = kInf;
            } else {
                const double T = c.T0 + c.muT * std::max(c.rn, 0.0);
                w.lo = -T;
                w.hi = T;
            }
        }
    }
    const size_t nr = rows_.size();
    r_.assign(nr, 0.0);
    set_.assign(nr, 0);
    // the start: the warm-start impulses and the velocities they give
    for (int k = 0; k < nc; ++k) {
        const Contact& c = contacts[k];
        r_[2 * k] = c.rn;
        r_[2 * k + 1] = c.rt;
    }
    auto row_u = [&](const Row& w, const std::vector<double>& z) {
        double u = w.u0;
        for (int j = 0; j < w.nd; ++j) u += w.g[j] * z[w.dof[j]];
        return u;
    };
    // the primal-dual test: interior iff lo < r + rho (b - u - eps r) < hi
    auto classify = [&](const Row& w, double r, double u) -> int8_t {
        if (w.eps <= 0.0) return w.u0 > w.b ? -1 : (w.u0 < w.b && w.hi < kInf ? 1 : 0);
        if (w.hi <= w.lo) return -1;  // a zero friction bound: r = 0
        const double y = r + w.rho * (w.b - u - w.eps * r);
        return y <= w.lo ? -1 : (y >= w.hi ? 1 : 0);
    };
    // the last step's set where the row has one, else the primal-dual test at the warm start
    for (int k = 0; k < nc; ++k) {
        const Contact& c = contacts[k];
        for (int m = 0; m < 2; ++m) {
            const size_t q = 2 * static_cast<size_t>(k) + m;
            const int8_t prev = m == 0 ? c.set_n : c.set_t;
            set_[q] = prev != 2 && rows_[q].eps > 0.0 && rows_[q].hi > rows_[q].lo
                          ? prev : classify(rows_[q], r_[q], row_u(rows_[q], z_));
        }
    }
    std::vector<int8_t> set_new(nr);
    Eigen::VectorXd rhs(n_dofs), zsol(n_dofs);
    bool need_factor = true;
    bool ok = true;
    while (res.iterations < max_iter) {
        if (need_factor) {
            if (!factor(n_dofs, mass)) {
                ok = false;
                break;
            }
            ++res.factorizations;
        }
        ++res.iterations;
        // K z = sum_B g r_B + sum_A g (b - u0) / eps
        rhs.setZero();
        for (size_t k = 0; k < nr; ++k) {
            const Row& w = rows_[k];
            const double f = set_[k] == 0 ? (w.eps > 0.0 ? (w.b - w.u0) / w.eps : 0.0)
                                          : (set_[k] < 0 ? w.lo : w.hi);
            for (int j = 0; j < w.nd; ++j) rhs[w.dof[j]] += w.g[j] * f;
        }
        if (n_dofs > 0) zsol = ldlt_->solve(rhs);
        if (!zsol.allFinite()) {
            ok = false;
            break;
        }
        for (int i = 0; i < n_dofs; ++i) z_[i] = zsol[i];
        // impulses of the new iterate
        for (size_t k = 0; k < nr; ++k) {
            const Row& w = rows_[k];
            if (set_[k] == 0)
                r_[k] = w.eps > 0.0 ? (w.b - row_u(w, z_)) / w.eps : clampd(0.0, w.lo, w.hi);
            else
                r_[k] = set_[k] < 0 ? w.lo : w.hi;
        }
        // friction bounds from the normal impulses (Tresca fixed point)
        // the natural-map residual of the iterate [N s/m]: how far each row's
        // impulse is from what its law gives it (bound moves included)
        double viol = 0.0, rmax = 0.0;
        bool moved = false;
        for (int k = 0; k < nc; ++k) {
            const Contact& c = contacts[k];
            if (c.muT == 0.0) continue;
            Row& w = rows_[2 * k + 1];
            const double T = c.T0 + c.muT * std::max(r_[2 * k], 0.0);
            if (set_[2 * k + 1] != 0 && std::fabs(T - w.hi) > 1e-10 * (T + w.hi) + 1e-300) {
                moved = true;
                viol = std::max(viol, std::fabs(T - w.hi));
            }
            w.lo = -T;
            w.hi = T;
            if (set_[2 * k + 1] != 0) r_[2 * k + 1] = set_[2 * k + 1] < 0 ? -T : T;  // a sliding row follows its bound
        }
        for (size_t k = 0; k < nr; ++k) {
            const Row& w = rows_[k];
            const double u = row_u(w, z_);
            set_new[k] = classify(w, r_[k], u);
            rmax = std::max(rmax, std::fabs(r_[k]));
            if (w.eps <= 0.0) continue;
            const double y = r_[k] + w.rho * (w.b - u - w.eps * r_[k]);
            viol = std::max(viol, std::fabs(r_[k] - clampd(y, w.lo, w.hi)));
        }
        res.violation = viol;
        const bool same = set_new == set_;
        // a set that holds, or a residual at round-off (a row whose two states
        // give the same impulse to 1e-10 may flip for ever: accept it)
        if ((same && !moved) || viol <= 1e-10 * rmax) {
            res.converged = true;
            break;
        }
        need_factor = !same;  // only bound rows' impulses moved: same matrix
        set_.swap(set_new);
    }
    // the force balance residual M z - G^T r at the result
    {
        std::vector<double> g(n_dofs);
        for (int i = 0; i < n_dofs; ++i) g[i] = mass[i] * z_[i];
        for (size_t k = 0; k < nr; ++k) {
            const Row& w = rows_[k];
            for (int j = 0; j < w.nd; ++j) g[w.dof[j]] -= w.g[j] * r_[k];
        }
        double gm = 0.0;
        for (int i = 0; i < n_dofs; ++i) gm = std::max(gm, std::fabs(g[i]));
        res.residual = gm / h;
    }
    // not terminated: the rows and state keep the warm start, from which the
    // caller's NSGS fallback starts (a cycling iterate is a worse start)
    if (!ok || !res.converged) return res;
    // write the impulses and v+ = v_free + M^-1 H r (force balance exact)
    state = free_state;
    for (int k = 0; k < nc; ++k) {
        Contact& c = contacts[k];
        c.rn = r_[2 * k];
        c.rt = r_[2 * k + 1];
        c.status = (set_[2 * k] < 0 ? 1 : 0) | (set_[2 * k + 1] != 0 ? 2 : 0);
        c.set_n = set_[2 * k];
        c.set_t = set_[2 * k + 1];
        apply_impulse(state.data(), c, c.rn, c.rt);
    }
    return res;
}

}  // namespace rcd
