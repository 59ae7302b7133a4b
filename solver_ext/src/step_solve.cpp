// step_solve.cpp: the contact problem of a step: the visiting order, the
// compact hot rows, and the NSGS driver of nsgs.h on them, whose other rows
// act through the bodies' velocities.
#include "nsgs.h"
#include "pair2.h"  // D2: two doubles, one per lane
#include "world.h"

namespace rcd {

namespace {

// The time step's row source for the NSGS driver: the hot rows in visiting order, the
// other rows seen through the bodies' velocities. Momentum extrapolates the bodies in a
// pass between two sweeps and each row's impulse as the next sweep visits it (kFusedRows).
struct BodyRows {
    static constexpr bool kFusedRows = true;
    HotRow* rows;
    int n;
    BodyState* st;
    int n_bodies;
    double* mom_prev;  // momentum: 2 a row (the rows' last outputs), then 3 a body (their velocities)

    int size() const { return n; }
    HotRow& row(int k) const { return rows[k]; }
    double* impulse(int k) const { return &rows[k].rn; }
    double* prev(int k) const { return mom_prev + 2 * k; }

    // (un, ut) = H_k^T v from the bodies' velocities (rel_vel's arithmetic, in two lanes)
    D2 velocity(int, const HotRow& c) const {
        const BodyState& sa = st[c.a];
        const BodyState& sb = st[c.b];
        const D2 d = load2(sb.v.data()) - load2(sa.v.data());
        return ((make2(c.nx, -c.ny) * splat(d[0]) + make2(c.ny, c.nx) * splat(d[1])) + load2(&c.cnb) * splat(sb.w)) -
               load2(&c.cna) * splat(sa.w);
    }

    // v += M^-1 H dr, with the row's stored velocity changes per unit impulse (fill_row's arithmetic)
    void apply(int, const HotRow& c, D2 dr) const {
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

    // momentum after a sweep: the bodies' velocities extrapolated (the rows' impulses follow
    // in the next sweep, as it visits them)
    void extrapolate(double beta) const {
        const double a = 1.0 + beta;
        double* p = mom_prev + 2 * static_cast<size_t>(n);
        for (int i = 0; i < n_bodies; ++i, p += 3) {
            BodyState& s = st[i];
            extrapolate_in_place(s.v.x(), p[0], a, beta);
            extrapolate_in_place(s.v.y(), p[1], a, beta);
            extrapolate_in_place(s.w, p[2], a, beta);
        }
    }
};

// the fields the sweep reads and writes, copied from a contact record
void to_hot(const Contact& c, HotRow& r) {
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

}  // namespace

// the visiting order: a seeded shuffle, then the interleave (an index
// permutation: the records stay where prepare put them)
void World::order_rows(StepContext& ctx) {
    std::vector<int>& order = ctx.order;
    const int nc = static_cast<int>(ctx.contacts.size());
    order.resize(nc);
    for (int k = 0; k < nc; ++k) order[k] = k;
    // Fisher–Yates on splitmix64: the same order on every platform and
    // standard library (std::shuffle's algorithm is unspecified)
    if (cfg.shuffle)
        for (size_t i = order.size(); i > 1; --i) {
            const size_t j = static_cast<size_t>(rng.below(i));
            std::swap(order[i - 1], order[j]);
        }
    // visit rows as 0, m, 1, m+1, ... (m = half): consecutive local solves
    // then rarely share a body, so one solve's velocity update does not
    // stall the next one (measured +18 % updates/s; still a fixed order)
    if (nc > 2) {
        const int m = (nc + 1) / 2;
        ctx.scratch.clear();
        for (int i = 0; i < m; ++i) {
            ctx.scratch.push_back(order[i]);
            if (i + m < nc) ctx.scratch.push_back(order[i + m]);
        }
        order.swap(ctx.scratch);
    }
}

// ---- phase 3: solve: NSGS on the hot rows ----------------------------------
void World::solve(StepContext& ctx, rcd_step_stats& st) {
    order_rows(ctx);
    const int nc = static_cast<int>(ctx.contacts.size());
    st.n_contacts = nc;
    // the hot fields, compact and in visiting order
    ctx.hot.resize(nc);
    for (int i = 0; i < nc; ++i) to_hot(ctx.contacts[ctx.order[i]], ctx.hot[i]);
    const bool momentum = cfg.acceleration == RCD_ACCEL_MOMENTUM && nc > 0;
    if (momentum) ctx.mom_prev.resize(2 * ctx.hot.size() + 3 * state.size());  // rows, then bodies
    BodyRows rows{ctx.hot.data(), nc, state.data(), static_cast<int>(state.size()), ctx.mom_prev.data()};
    const NsgsResult r = nsgs(rows, NsgsSettings{cfg.tol, cfg.max_sweeps, cfg.min_sweeps, cfg.acceleration});
    for (int i = 0; i < nc; ++i) {
        Contact& c = ctx.contacts[ctx.order[i]];
        c.rn = ctx.hot[i].rn;
        c.rt = ctx.hot[i].rt;
        c.status = ctx.hot[i].status;
    }
    // the platens' force balance |F_driven - F_fixed + sum m g.d|: rows on a driven or fixed
    // body, with the sign of their share of F_driven - F_fixed (see update_bonds)
    double f = weight_along_drive;
    for (int k = 0; k < nc; ++k) {
        const HotRow& c = ctx.hot[k];
        const PlatenShare ps = platen_share(bodies[c.a].kind, bodies[c.b].kind);
        const double s = ps.driven - ps.fixed;
        if (s == 0.0) continue;
        const Vec2 n(c.nx, c.ny);
        f += s * (c.rn * n + c.rt * perp(n)).dot(drive_dir) / cfg.h;
    }
    st.sweeps = r.sweeps;
    st.converged = r.converged ? 1 : 0;
    st.error = r.error;
    st.residual = std::fabs(f);
    ctx.sweeps = r.sweeps;
    ctx.error = r.error;
}

}  // namespace rcd
