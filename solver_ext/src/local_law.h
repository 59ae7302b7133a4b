// local_law.h: the exact 2x2 local solve of every contact law (internal).
//
// The one implementation, called by the NSGS sweep (nsgs.h) for both of its
// row sources: the time step's rows on the bodies (step_solve.cpp) and the
// rows of an assembled Delassus matrix (local_nsgs.cpp,
// rcd_solve_local_problem), so that both solve the very same local problem.
// Not part of the C surface.
#ifndef ROCKCD_LOCAL_LAW_H
#define ROCKCD_LOCAL_LAW_H

#include <algorithm>
#include <cmath>

#include "pair2.h"  // D2: two doubles, one per lane

namespace rcd {

// Exact 2x2 solve: see the law in the derivation at the top of solver.cpp.
// Returns the status bits (1: open, at the tensile limit; 2: sliding).
//
// Row is any type with the members the law reads: wnn, wnt, wtt (the local
// Delassus block, symmetric positive definite, with wnn, wnt and wnt, wtt
// adjacent), idet (1 / its determinant), A, T0, muT (law parameters,
// impulses) and bn, bt (velocity targets, adjacent).
// Given q = u - W_cc r0 (the contact's velocity without its own impulse) and
// the current impulse r0 (used only for the tolerance and the last-resort
// step) it writes into x the impulse (rn, rt) that satisfies the law.
//
// The law's tolerance for a row and impulse (rn, rt): the cases below accept
// a candidate that violates its conditions by no more than this.
template <class Row>
inline double local_eps(const Row& c, double rn, double rt) {
    return 1e-12 * (std::fabs(c.A) + std::fabs(c.T0) + std::fabs(rn) + std::fabs(rt)) + 1e-300;
}

template <class Row>
inline int solve_local_after_stick(const Row& c, double qn, double qt, double eps, double& rn, double& rt);

// The first two cases, the commonest, in two lanes (the sweep's hot path), then the others.
template <class Row>
inline int solve_local(const Row& c, D2 q, D2 r0, D2& x) {
    // a frictional contact that separates by itself: r = 0 (the commonest
    // case for detected contacts, tested first; it is the "open" case below)
    if (c.A == 0.0 && c.T0 == 0.0 && q[0] >= c.bn) {
        x = splat(0.0);
        return 1;
    }
    // closed, stick: u = b, x = W_cc^-1 (b - q) = (wtt en - wnt et, wnn et - wnt en) / det
    const double eps = local_eps(c, r0[0], r0[1]);
    const D2 e = load2(&c.bn) - q;  // (bn - qn, bt - qt)
    x = (make2(c.wtt, c.wnn) * e - splat(c.wnt) * make2(e[1], e[0])) * splat(c.idet);
    if (x[0] >= -c.A - eps && std::fabs(x[1]) <= c.T0 + c.muT * std::max(x[0], 0.0) + eps) return 0;
    double rn = r0[0], rt = r0[1];
    const int status = solve_local_after_stick(c, q[0], q[1], eps, rn, rt);
    x = make2(rn, rt);
    return status;
}

// The cases after the two above (sliding, open), in order, for a row that is
// neither a separating frictional contact nor in stick; eps = local_eps(c,
// rn, rt), and (rn, rt) carry the current impulse in and the solution out.
template <class Row>
inline int solve_local_after_stick(const Row& c, double qn, double qt, double eps, double& rn, double& rt) {
    const double wnn = c.wnn, wnt = c.wnt, wtt = c.wtt;
    const double A = c.A, T0 = c.T0, mu = c.muT, bn = c.bn, bt = c.bt;
    // closed, sliding with sign s: r_t = -s T(r_n), u_n = b_n
    for (int k = 0; k < 2; ++k) {
        const double s = k == 0 ? 1.0 : -1.0;
        // branch r_n >= 0 (T = T0 + mu r_n)
        if (mu > 0.0) {
            const double den = wnn - s * mu * wnt;
            if (den > 0.0) {
                const double xn = (bn - qn + s * wnt * T0) / den;
                const double xt = -s * (T0 + mu * xn);
                const double ut = wnt * xn + wtt * xt + qt - bt;
                if (xn >= -eps && s * ut >= -eps) {
                    rn = xn;
                    rt = xt;
                    return 2;
                }
            }
        }
        // branch r_n < 0 (T = T0)
        {
            const double xt = -s * T0;
            const double xn = (bn - qn - wnt * xt) / wnn;
            const double ut = wnt * xn + wtt * xt + qt - bt;
            if (xn >= -A - eps && (mu == 0.0 || xn <= eps) && s * ut >= -eps) {
                rn = xn;
                rt = xt;
                return 2;
            }
        }
    }
    // open (r_n = -A), stick
    {
        const double xn = -A;
        const double xt = (bt - qt - wnt * xn) / wtt;
        const double un = wnn * xn + wnt * xt + qn - bn;
        if (std::fabs(xt) <= T0 + eps && un >= -eps) {
            rn = xn;
            rt = xt;
            return 1;
        }
    }
    // open, sliding
    for (int k = 0; k < 2; ++k) {
        const double s = k == 0 ? 1.0 : -1.0;
        const double xn = -A, xt = -s * T0;
        const double un = wnn * xn + wnt * xt + qn - bn;
        const double ut = wnt * xn + wtt * xt + qt - bt;
        if (un >= -eps && s * ut >= -eps) {
            rn = xn;
            rt = xt;
            return 3;
        }
    }
    // no case fits (round-off at a case boundary): one projected step
    double xn = std::max(-A, rn - (wnn * rn + wnt * rt + qn - bn) / wnn);
    double T = T0 + mu * std::max(xn, 0.0);
    double xt = std::clamp(rt - (wnt * xn + wtt * rt + qt - bt) / wtt, -T, T);
    rn = xn;
    rt = xt;
    return (xn <= -A ? 1 : 0) | (std::fabs(xt) >= T ? 2 : 0);
}

}  // namespace rcd

#endif  // ROCKCD_LOCAL_LAW_H
