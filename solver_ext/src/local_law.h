// local_law.h: the exact 2x2 local solve of every contact law (internal).
//
// Shared by the body-based NSGS sweep (solver.cpp) and the sweep on an
// assembled Delassus matrix (local_nsgs.cpp, rcd_solve_local_problem), so
// that both solve the very same local problem. Not part of the C surface.
#ifndef ROCKCD_LOCAL_LAW_H
#define ROCKCD_LOCAL_LAW_H

#include <algorithm>
#include <cmath>

namespace rcd {

// Exact 2x2 solve: see the law in the derivation at the top of solver.cpp.
// Returns the status bits (1: open, at the tensile limit; 2: sliding).
//
// Row is any type with the members the law reads: wnn, wnt, wtt (the local
// Delassus block, symmetric positive definite), idet (1 / its determinant),
// A, T0, muT (law parameters, impulses) and bn, bt (velocity targets).
// Given q = u - W_cc r_c (the contact's velocity without its own impulse) it
// writes the impulse (rn, rt) that satisfies the law; rn, rt also carry the
// current impulse in (used only for the tolerance and the fallback step).
//
// The law's tolerance for a row and impulse (rn, rt): the cases below accept
// a candidate that violates its conditions by no more than this.
template <class Row>
inline double local_eps(const Row& c, double rn, double rt) {
    return 1e-12 * (std::fabs(c.A) + std::fabs(c.T0) + std::fabs(rn) + std::fabs(rt)) + 1e-300;
}

template <class Row>
inline int solve_local_after_stick(const Row& c, double qn, double qt, double eps, double& rn, double& rt);

template <class Row>
inline int solve_local(const Row& c, double qn, double qt, double& rn, double& rt) {
    const double wnn = c.wnn, wnt = c.wnt, wtt = c.wtt;
    const double A = c.A, T0 = c.T0, mu = c.muT, bn = c.bn, bt = c.bt;
    const double eps = local_eps(c, rn, rt);
    // a frictional contact that separates by itself: r = 0 (the commonest
    // case for detected contacts, tested first; it is the "open" case below)
    if (A == 0.0 && T0 == 0.0 && qn >= bn) {
        rn = 0.0;
        rt = 0.0;
        return 1;
    }
    // closed, stick: u = b
    {
        const double en = bn - qn, et = bt - qt;
        const double xn = (wtt * en - wnt * et) * c.idet;
        const double xt = (wnn * et - wnt * en) * c.idet;
        if (xn >= -A - eps && std::fabs(xt) <= T0 + mu * std::max(xn, 0.0) + eps) {
            rn = xn;
            rt = xt;
            return 0;
        }
    }
    return solve_local_after_stick(c, qn, qt, eps, rn, rt);
}

// The cases after the two above (sliding, open), in solve_local's order,
// for a row that is neither a separating frictional contact nor in stick
// (the NSGS sweep tests those two itself); eps = local_eps(c, rn, rt).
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
