// rows.h: the records one step works on (internal to the solver).
//
// Shared by the step phases (prepare.cpp, step_solve.cpp, integrate.cpp):
// the bodies' hot state, their cold data, the bond points and the contact
// rows of a step. Not part of the C surface.
#ifndef ROCKCD_ROWS_H
#define ROCKCD_ROWS_H

#include <cmath>
#include <cstdint>

#include "collide.h"
#include "rockcd_solver.h"

namespace rcd {

// Hot per-body state the sweep touches: velocity and inverse mass. One
// 64-byte cache line per body (aligned, padded from 56 bytes), so that a
// body's velocity and inverse mass are one line to fetch, never two.
struct alignas(64) BodyState {
    Vec2 v;
    double w;
    double axx, axy, ayy;  // translational inverse mass (2x2 symmetric)
    double inv_i;          // rotational inverse inertia
};

// Cold per-body data.
struct Body {
    int kind;
    double mass, inertia;
    Vec2 x;
    double phi;
    int v0, nv;  // polygon in body frame: local_verts[v0 .. v0+nv)
};

// One bonded contact point (two per interface).
struct BondPoint {
    int a, b;
    int iface;
    Vec2 la, lb;    // material point in a's and b's frames
    Vec2 na, nb;    // edge normal in a's frame (a->b) and in b's frame (b->a)
    double share;   // s = l/2 [m]
    double g_ref = 0.0, s_ref = 0.0;  // plastic reference of gap and slip
    double g_n = 0.0, g_t = 0.0;      // accumulated opening and slip
    int state = RCD_BOND_INTACT;
    int break_step = -1;
    double rn = 0.0, rt = 0.0;        // last impulses (warm start)
    double rn_prev = 0.0, rt_prev = 0.0;  // the step before
};

// Contact row the sweep works on. The first nb rows are bond points.
struct Contact {
    int a, b;
    int bond;            // index of the bond point, -1 for a frictional contact
    Vec2 n, t;
    double cna, cta, cnb, ctb;  // r x n, r x t for a and b
    // velocity change per unit impulse of a and b: (dvx, dvy, dw) for n and t
    double ja_n[3], ja_t[3], jb_n[3], jb_t[3];
    double wnn, wnt, wtt;       // local Delassus block
    double idet;                // 1 / det W
    double A, T0, muT;          // law parameters (impulses)
    double bn, bt;              // velocity targets
    double rn, rt;              // impulse
    double un0, ut0;            // u- (start of step), for u^theta
    double gap;
    Vec2 p;                     // contact point at the start of the step [m]
    uint64_t key;               // warm-start key of a frictional contact
    int status;                 // 1 open (at tensile limit), 2 sliding
    double rn0, rt0;            // impulse the sweep started from (warm start), for rcd_world_get_problem
};

// The fields of a contact row the NSGS sweep reads and writes, compact
// (256 bytes against the full record's ~330), laid out in visiting order and
// in 16-byte aligned pairs that the sweep loads as two-lane values
// (pair2.h). The velocity changes per unit impulse (ja, jb) are copied from
// the contact record: recomputing them from the bodies' inverse masses in
// every sweep cost more than reading them.
struct alignas(16) HotRow {
    int32_t a, b, status, still;  // still: bit 0 a, bit 1 b has no inverse mass (a banded sweep skips its write)
    double nx, ny;              // normal (the tangent is perp(n) = (-ny, nx))
    double cna, cta, cnb, ctb;  // r x n, r x t for a and b
    double wnn, wnt, wtt, idet; // local Delassus block (with its shift) and 1 / det
    double bn, bt, rn, rt;      // velocity targets; impulse
    double A, T0, muT, pad2_;   // law
    double ja_n[2], ja_t[2], jb_n[2], jb_t[2];  // (dvx, dvy) of a and b per unit rn, rt
    double ja_w[2], jb_w[2];    // dw of a and b per unit (rn, rt)
};

// v += M^-1 H_c (rn, rt): the velocity change of contact c's impulse on its two
// bodies (the warm start).
inline void apply_impulse(BodyState* st, const Contact& c, double rn, double rt) {
    BodyState& sa = st[c.a];
    BodyState& sb = st[c.b];
    sb.v.x() += c.jb_n[0] * rn + c.jb_t[0] * rt;
    sb.v.y() += c.jb_n[1] * rn + c.jb_t[1] * rt;
    sb.w += c.jb_n[2] * rn + c.jb_t[2] * rt;
    sa.v.x() -= c.ja_n[0] * rn + c.ja_t[0] * rt;
    sa.v.y() -= c.ja_n[1] * rn + c.ja_t[1] * rt;
    sa.w -= c.ja_n[2] * rn + c.ja_t[2] * rt;
}

// (un, ut) = H_c^T v: the relative velocity of contact c's points in the
// bodies' state st (World::rel_vel)
inline void rel_vel(const BodyState* st, const Contact& c, double& un, double& ut) {
    const BodyState& sa = st[c.a];
    const BodyState& sb = st[c.b];
    const Vec2 dv = sb.v - sa.v;
    un = c.n.dot(dv) + c.cnb * sb.w - c.cna * sa.w;
    ut = c.t.dot(dv) + c.ctb * sb.w - c.cta * sa.w;
}

// (cos phi, sin phi) by +, - and * alone: the same bits on every machine, where libm's sin and cos
// round some arguments differently in their FMA and SSE2 variants (glibc picks one by CPU). The
// angle is reduced exactly to an eighth of a turn and a Taylor polynomial in turns (the same one as
// rockcd.core.geometry.cos_sin_turns) gives both within about 1 ulp, exact (0, +-1) at quarter turns.
inline void cos_sin(double phi, double& c, double& s) {
    static const double kSin[10] = {6.283185307179586, -41.34170224039976, 81.60524927607506,
                                    -76.70585975306139, 42.058693944897655, -15.09464257682299,
                                    3.819952584848282, -0.7181223017785006, 0.10422916220813984,
                                    -0.012031585942120627};
    static const double kCos[11] = {1.0, -19.739208802178716, 64.9393940226683, -85.45681720669373,
                                    60.24464137187666, -26.4262567833744, 7.903536371318469,
                                    -1.714390711088672, 0.28200596845579123, -0.03638284114254567,
                                    0.0037798342006800396};
    const double t = phi * 0.15915494309189535;  // turns (1 / 2 pi, rounded)
    const double r = t - std::nearbyint(t);      // exact, in [-1/2, 1/2]
    const double q = std::nearbyint(4.0 * r);    // quarter turns, -2..2
    const double f = r - 0.25 * q;               // exact, in [-1/8, 1/8]
    const double z = f * f;
    double ps = kSin[9], pc = kCos[10];
    for (int k = 8; k >= 0; --k) ps = ps * z + kSin[k];
    for (int k = 9; k >= 0; --k) pc = pc * z + kCos[k];
    ps *= f;
    switch (((static_cast<int>(q) % 4) + 4) % 4) {
        case 0: c = pc; s = ps; break;
        case 1: c = -ps; s = pc; break;
        case 2: c = -pc; s = -ps; break;
        default: c = ps; s = -pc; break;
    }
    c += 0.0;  // no negative zeros
    s += 0.0;
}

}  // namespace rcd

#endif  // ROCKCD_ROWS_H
