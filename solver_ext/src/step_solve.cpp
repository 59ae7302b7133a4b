// step_solve.cpp: the contact problem of a step: the visiting order, NSGS
// on compact hot rows, and its momentum.
#include "world.h"
#include "local_law.h"  // solve_local: the exact 2x2 solve

#include "pair2.h"      // D2: two doubles, one per lane

namespace rcd {

// ---- phase 4: the contact problem (NSGS) ----------------------------------
void World::solve(rcd_step_stats& st) {
    order_rows();
    st.n_contacts = static_cast<int>(contacts.size());
    nsgs(st);
}

// the visiting order: a seeded shuffle, then the interleave (an index
// permutation: the records stay where prepare_contacts put them)
void World::order_rows() {
    const int nc = static_cast<int>(contacts.size());
    order.resize(nc);
    for (int k = 0; k < nc; ++k) order[k] = k;
    if (cfg.shuffle) shuffle_rows();
    // visit rows as 0, m, 1, m+1, ... (m = half): consecutive local solves
    // then rarely share a body, so one solve's velocity update does not
    // stall the next one (measured +18 % updates/s; still a fixed order)
    if (nc > 2) {
        const int m = (nc + 1) / 2;
        scratch.clear();
        for (int i = 0; i < m; ++i) {
            scratch.push_back(order[i]);
            if (i + m < nc) scratch.push_back(order[i + m]);
        }
        order.swap(scratch);
    }
}

// Fisher–Yates on splitmix64: the same order on every platform and
// standard library (std::shuffle's algorithm is unspecified)
void World::shuffle_rows() {
    for (size_t i = order.size(); i > 1; --i) {
        const size_t j = static_cast<size_t>(rng.below(i));
        std::swap(order[i - 1], order[j]);
    }
}

namespace {

// v += M^-1 H dr for a hot row, with the contact's stored velocity changes
// per unit impulse (fill_row's arithmetic)
inline void hot_apply(BodyState* st, const HotRow& c, D2 dr) {
    BodyState& sa = st[c.a];
    BodyState& sb = st[c.b];
    const D2 drn = splat(dr[0]), drt = splat(dr[1]);
    store2(sb.v.data(), load2(sb.v.data()) + (load2(c.jb_n) * drn + load2(c.jb_t) * drt));
    const D2 jwb = load2(c.jb_w) * dr;
    sb.w += jwb[0] + jwb[1];
    store2(sa.v.data(), load2(sa.v.data()) - (load2(c.ja_n) * drn + load2(c.ja_t) * drt));
    const D2 jwa = load2(c.ja_w) * dr;
    sa.w -= jwa[0] + jwa[1];
}

// One sweep over the hot rows: each row's exact local solve, its impulse
// change applied to the bodies at once (Gauss–Seidel), and the sums of the
// W-norms of the changes (num) and of the impulses (den). A template per
// momentum mode, so that the row loop carries no branch on the settings.
//
// Momentum (World::momentum_after_sweep has already extrapolated the bodies'
// velocities): each row's impulse G, the last sweep's output, is kept in
// prev[2k..2k+1] as the next sweep's G_prev when the row is visited, and for
// kMom == kMomMix first extrapolated to r = (1 + beta) G - beta G_prev, the
// arithmetic a separate pass over the rows between the sweeps would do (same
// operations, same bits), without that pass's second walk over the rows.
enum { kMomOff = 0, kMomKeep = 1, kMomMix = 2 };

template <int kMom>
void sweep_rows(HotRow* rows, int nc, BodyState* st, double beta, double* prev, double& num_out,
                double& den_out) {
    D2 acc = splat(0.0);  // (num, den)
    const D2 mom_a = splat(1.0 + beta), mom_b = splat(beta);
    for (int k = 0; k < nc; ++k) {
        HotRow& c = rows[k];
        D2 r0 = load2(&c.rn);  // the impulse the local solve starts from
        if (kMom != kMomOff) {
            const D2 g = r0;
            if (kMom == kMomMix) r0 = mom_a * g - mom_b * load2(prev + 2 * k);
            store2(prev + 2 * k, g);
        }
        // relative velocity (un, ut) from the bodies' velocities (as rel_vel)
        const BodyState& sa = st[c.a];
        const BodyState& sb = st[c.b];
        const D2 d = load2(sb.v.data()) - load2(sa.v.data());
        const D2 u = ((make2(c.nx, -c.ny) * splat(d[0]) + make2(c.ny, c.nx) * splat(d[1])) +
                      load2(&c.cnb) * splat(sb.w)) -
                     load2(&c.cna) * splat(sa.w);
        // q = u - W r : the contact's velocity without its own impulse
        const D2 w1 = load2(&c.wnn), w2 = load2(&c.wnt);  // (wnn, wnt), (wnt, wtt)
        const D2 q = (u - w1 * splat(r0[0])) - w2 * splat(r0[1]);
        // solve_local's first two cases (a separating frictional contact;
        // stick: the commonest) inline with its arithmetic, then its others
        D2 x;
        int status;
        if (c.A == 0.0 && c.T0 == 0.0 && q[0] >= c.bn) {
            x = splat(0.0);
            status = 1;
        } else {
            const double eps = local_eps(c, r0[0], r0[1]);
            const D2 e = load2(&c.bn) - q;  // (bn - qn, bt - qt)
            x = (make2(c.wtt, c.wnn) * e - splat(c.wnt) * make2(e[1], e[0])) * splat(c.idet);
            if (x[0] >= -c.A - eps && std::fabs(x[1]) <= c.T0 + c.muT * std::max(x[0], 0.0) + eps) {
                status = 0;
            } else {
                double rn = r0[0], rt = r0[1];
                status = solve_local_after_stick(c, q[0], q[1], eps, rn, rt);
                x = make2(rn, rt);
            }
        }
        c.status = status;
        const D2 dx = x - r0;
        hot_apply(st, c, dx);
        const D2 r = r0 + dx;
        store2(&c.rn, r);
        // (drn (W dr)_n, drt (W dr)_t) and the same for r: num and den
        const D2 pn = dx * (w1 * splat(dx[0]) + w2 * splat(dx[1]));
        const D2 pd = r * (w1 * splat(r[0]) + w2 * splat(r[1]));
        acc = acc + (make2(pn[0], pd[0]) + make2(pn[1], pd[1]));
    }
    num_out = acc[0];
    den_out = acc[1];
}

}  // namespace

void World::nsgs(rcd_step_stats& st) {
    const int nc = static_cast<int>(contacts.size());
    // the hot fields, compact and in visiting order
    hot.resize(nc);
    for (int i = 0; i < nc; ++i) {
        const Contact& c = contacts[order[i]];
        HotRow& r = hot[i];
        r.a = c.a;
        r.b = c.b;
        r.status = 0;
        r.nx = c.n.x();
        r.ny = c.n.y();
        r.cna = c.cna;
        r.cta = c.cta;
        r.cnb = c.cnb;
        r.ctb = c.ctb;
        r.wnn = c.wnn;
        r.wnt = c.wnt;
        r.wtt = c.wtt;
        r.idet = c.idet;
        r.A = c.A;
        r.T0 = c.T0;
        r.muT = c.muT;
        r.bn = c.bn;
        r.bt = c.bt;
        r.rn = c.rn;
        r.rt = c.rt;
        for (int j = 0; j < 2; ++j) {
            r.ja_n[j] = c.ja_n[j];
            r.ja_t[j] = c.ja_t[j];
            r.jb_n[j] = c.jb_n[j];
            r.jb_t[j] = c.jb_t[j];
        }
        r.ja_w[0] = c.ja_n[2];
        r.ja_w[1] = c.ja_t[2];
        r.jb_w[0] = c.jb_n[2];
        r.jb_w[1] = c.jb_t[2];
    }
    // the platens' force balance: rows on a driven or fixed body, with the
    // sign of their share of F_driven - F_fixed (see update_bonds_and_store)
    platen_rows.clear();
    for (int k = 0; k < nc; ++k) {
        const PlatenShare ps = platen_share(bodies[hot[k].a].kind, bodies[hot[k].b].kind);
        const double s = ps.driven - ps.fixed;
        if (s != 0.0) platen_rows.push_back({k, s});
    }
    auto imbalance = [&]() {
        double f = weight_along_drive;
        for (const auto& pr : platen_rows) {
            const HotRow& c = hot[pr.first];
            const Vec2 n(c.nx, c.ny);
            f += pr.second * (c.rn * n + c.rt * perp(n)).dot(drive_dir) / cfg.h;
        }
        return std::fabs(f);
    };
    int sweep = 0;
    double err = 0.0;
    bool conv = nc == 0;
    // momentum: the sweeps after the first keep each row's output, and extrapolate it when
    // momentum_after_sweep set mom_beta != 0 (it extrapolates the bodies itself)
    const bool momentum = cfg.acceleration == RCD_ACCEL_MOMENTUM && nc > 0;
    mom_beta = 0.0;
    if (momentum) {
        mom.begin();
        mom_prev.resize(2 * hot.size() + 3 * state.size());  // rows, then bodies
    }
    while (!conv && sweep < cfg.max_sweeps) {
        double num = 0.0, den = 0.0;
        if (momentum && sweep > 0) {
            if (mom_beta != 0.0)
                sweep_rows<kMomMix>(hot.data(), nc, state.data(), mom_beta, mom_prev.data(), num, den);
            else
                sweep_rows<kMomKeep>(hot.data(), nc, state.data(), mom_beta, mom_prev.data(), num, den);
        } else {
            sweep_rows<kMomOff>(hot.data(), nc, state.data(), mom_beta, mom_prev.data(), num, den);
        }
        ++sweep;
        err = den > 0.0 ? std::sqrt(num / den) : (num > 0.0 ? INFINITY : 0.0);
        conv = sweep >= cfg.min_sweeps && err <= cfg.tol;
        // the next sweep starts from the extrapolated iterate
        if (momentum && !conv && sweep < cfg.max_sweeps) momentum_after_sweep(num);
    }
    for (int i = 0; i < nc; ++i) {
        Contact& c = contacts[order[i]];
        c.rn = hot[i].rn;
        c.rt = hot[i].rt;
        c.status = hot[i].status;
    }
    st.sweeps = sweep;
    st.converged = conv ? 1 : 0;
    st.error = err;
    st.residual = imbalance();
    last_sweeps = sweep;
    last_error = err;
}

void World::momentum_after_sweep(double num) {
    // x = (1 + beta) G_k - beta G_{k-1}, element by element, with the sweep's output kept as
    // G_{k-1} of the next one (beta = 0: no extrapolation, output kept): here for the bodies'
    // velocities, and for the rows' impulses by the next sweep as it visits each row
    // (sweep_rows: one walk over the rows fewer)
    const int nc = static_cast<int>(hot.size());
    const int nb = static_cast<int>(state.size());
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
}

}  // namespace rcd
