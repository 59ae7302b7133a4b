// step_solve.cpp: the contact problem of a step: the visiting order, the
// compact hot rows, and the NSGS driver of nsgs.h on them, whose other rows
// act through the bodies' velocities; a banded order's sweep on threads.
#include <algorithm>

#ifdef ROCKCD_OPENMP
#include <omp.h>
#endif

#include "nsgs.h"
#include "pair2.h"  // D2: two doubles, one per lane
#include "world.h"

namespace rcd {

namespace {

// The time step's row source for the NSGS driver: the hot rows in visiting order, the
// other rows seen through the bodies' velocities. Momentum extrapolates the bodies in a
// pass between two sweeps and each row's impulse as the next sweep visits it (kFusedRows).
// kStill: apply() leaves a body without inverse mass alone (its change is zero, but rows
// of bands solved at once on several threads may share a platen: no write, no race).
template <bool kStill>
struct BodyRowsT {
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
        if (!kStill || !(c.still & 2)) {
            store2(sb.v.data(), load2(sb.v.data()) + (load2(c.jb_n) * drn + load2(c.jb_t) * drt));
            const D2 jwb = load2(c.jb_w) * dr;
            sb.w += jwb[0] + jwb[1];
        }
        if (!kStill || !(c.still & 1)) {
            store2(sa.v.data(), load2(sa.v.data()) - (load2(c.ja_n) * drn + load2(c.ja_t) * drt));
            const D2 jwa = load2(c.ja_w) * dr;
            sa.w -= jwa[0] + jwa[1];
        }
    }

    // momentum after a sweep: the bodies' velocities extrapolated (the rows' impulses follow
    // in the next sweep, as it visits them)
    void extrapolate(double beta) const { extrapolate_bodies(beta, 0, n_bodies); }

    // bodies [i0, i1) of that pass
    void extrapolate_bodies(double beta, int i0, int i1) const {
        const double a = 1.0 + beta;
        double* p = mom_prev + 2 * static_cast<size_t>(n) + 3 * static_cast<size_t>(i0);
        for (int i = i0; i < i1; ++i, p += 3) {
            BodyState& s = st[i];
            extrapolate_in_place(s.v.x(), p[0], a, beta);
            extrapolate_in_place(s.v.y(), p[1], a, beta);
            extrapolate_in_place(s.w, p[2], a, beta);
        }
    }
};

using BodyRows = BodyRowsT<false>;
using BandedRows = BodyRowsT<true>;

// a body no impulse moves: no inverse mass (fixed, or driven at an imposed velocity)
inline bool still(const BodyState& s) { return s.axx == 0.0 && s.axy == 0.0 && s.ayy == 0.0 && s.inv_i == 0.0; }

// Unit u's rows in order, their Quad terms summed row after row into terms[2u], terms[2u + 1]
template <int kMode>
inline void sweep_unit(const BandedRows& src, const BandLayout& L, int u, D2 mom_a, D2 mom_b, double* terms) {
    D2 acc = splat(0.0);
    for (int k = L.unit[u], e = L.unit[u + 1]; k < e; ++k) acc = acc + update_row<kMode>(src, k, mom_a, mom_b);
    store2(terms + 2 * u, acc);
}

// (num, den): the sums of the units that have rows, added in unit order: the same bits for any
// thread count (an empty unit's sum is not read: a team does not write it)
inline void sum_units(const double* terms, const BandLayout& L, double& num, double& den) {
    D2 acc = splat(0.0);
    for (int u = 0; u + 1 < static_cast<int>(L.unit.size()); ++u)
        if (L.unit[u + 1] > L.unit[u]) acc = acc + load2(terms + 2 * u);
    num = acc[0];
    den = acc[1];
}

// A banded sweep (RCD_ORDER_BANDED) on one thread: every unit in layout order.
template <int kMode>
void banded_sweep(const BandedRows& src, const BandLayout& L, double beta, double* terms, double& num, double& den) {
    const D2 mom_a = splat(1.0 + beta), mom_b = splat(beta);
    const int n_units = static_cast<int>(L.unit.size()) - 1;
    for (int u = 0; u < n_units; ++u) sweep_unit<kMode>(src, L, u, mom_a, mom_b, terms);
    sum_units(terms, L, num, den);
}

#ifdef ROCKCD_OPENMP
// The banded rows as one of a team's threads sees them: the team runs the NSGS driver together,
// each thread the same loop on the same numbers (each adds every sweep's (num, den) itself, in
// the same order), so each takes the same decisions; a sweep's phases are shared out by units,
// the tail is thread 0's, and momentum's extrapolation of the bodies is split by body ranges.
struct TeamRows : BandedRows {
    int t, nt;
    void extrapolate(double beta) const {
        extrapolate_bodies(beta, static_cast<int>(static_cast<long>(n_bodies) * t / nt),
                           static_cast<int>(static_cast<long>(n_bodies) * (t + 1) / nt));
#pragma omp barrier
    }
};

// One sweep by thread src.t of the team: its units of each phase (those whose middle row falls in
// its share of the phase's rows; a phase's units share no moving body, so the split changes no
// arithmetic), a barrier after each non-empty phase; thread 0 sweeps the tail, if any, before a
// last barrier; then every thread adds the units' sums itself, in unit order (the same bits).
// terms: this sweep's half of a double buffer, so that a thread still adding this sweep's sums
// never reads a term the next sweep is writing.
template <int kMode>
void team_sweep(const TeamRows& src, const BandLayout& L, double beta, double* terms, double& num, double& den) {
    const D2 mom_a = splat(1.0 + beta), mom_b = splat(beta);
    const int n_units = static_cast<int>(L.unit.size()) - 1;
    for (int p = 0; p + 1 < static_cast<int>(L.phase.size()); ++p) {
        const int u0 = L.phase[p], u1 = L.phase[p + 1];
        const long r0 = L.unit[u0], rows = L.unit[u1] - r0;
        if (rows == 0) continue;  // an empty phase: no work and no barrier (every thread skips it alike)
        // this thread's units: those whose middle row falls in its share of the phase's rows
        const long lo = 2 * r0 + 2 * rows * src.t / src.nt, hi = 2 * r0 + 2 * rows * (src.t + 1) / src.nt;
        for (int u = u0; u < u1; ++u) {
            const long mid2 = static_cast<long>(L.unit[u]) + L.unit[u + 1];  // twice the middle
            if (mid2 >= lo && mid2 < hi) sweep_unit<kMode>(src, L, u, mom_a, mom_b, terms);
        }
#pragma omp barrier
    }
    if (L.tail < L.unit[n_units]) {
        if (src.t == 0)
            for (int u = L.phase.back(); u < n_units; ++u) sweep_unit<kMode>(src, L, u, mom_a, mom_b, terms);
#pragma omp barrier
    }
    sum_units(terms, L, num, den);
}
#endif

// the fields the sweep reads and writes, copied from a contact record
void to_hot(const Contact& c, HotRow& r) {
    r.a = c.a;
    r.b = c.b;
    r.status = 0;
    r.still = 0;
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
    if (cfg.order == RCD_ORDER_BANDED) {
        band_rows(ctx);
        return;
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

// The bands of the banded order: the moving bodies ranked by their height across the drive
// at the first step (a force-driven platen ranks with them), cut into n_bands runs of equal
// count; a body no impulse moves has none (-1). n_bands depends on the free bodies alone.
void World::assign_bands() {
    const int nb = static_cast<int>(bodies.size());
    std::vector<std::pair<double, int>> rank;
    int n_free = 0;
    for (int i = 0; i < nb; ++i) {
        if (still(state[i])) continue;
        rank.emplace_back(-bodies[i].x.dot(drive_dir), i);  // height against the drive
        if (bodies[i].kind == RCD_BODY_FREE) ++n_free;
    }
    std::sort(rank.begin(), rank.end());
    n_bands = std::min(kMaxBands, std::max(2, n_free / kBandCells));
    band.assign(nb, -1);
    const long m = static_cast<long>(rank.size());
    for (long r = 0; r < m; ++r) band[rank[r].second] = static_cast<int>(r * n_bands / std::max(m, 1L));
}

// The banded order (RCD_ORDER_BANDED, see rockcd_solver.h): ctx.order (identity or shuffled)
// split into units, each run in that order interleaved as 0, m, 1, m+1, ...: phase 0 the
// bands' rows (both bodies in one band, or one band and a body that does not move), phase 1
// the rows across cuts 0, 2, 4, ... (cut j between bands j and j + 1), phase 2 those across
// cuts 1, 3, ..., and last the tail: rows across bands further apart.
void World::band_rows(StepContext& ctx) {
    if (band.empty()) assign_bands();
    std::vector<int>& order = ctx.order;
    const int nc = static_cast<int>(order.size());
    const int P = n_bands;
    // unit ids in layout order: bands 0..P-1, even cuts, odd cuts, tail
    const int n_even = P / 2, n_units = 2 * P;  // P bands, P - 1 cuts, the tail
    auto cut_unit = [P, n_even](int j) { return P + ((j % 2 == 0) ? j / 2 : n_even + j / 2); };
    const int tail_unit = n_units - 1;
    ctx.unit_of.resize(nc);
    std::vector<int> count(n_units + 1, 0);
    for (int i = 0; i < nc; ++i) {
        const Contact& c = ctx.contacts[order[i]];
        const int ba = band[c.a], bb = band[c.b];
        int u;
        if (ba < 0 && bb < 0)
            u = tail_unit;  // two bodies that do not move (no such row is made; kept safe)
        else if (ba < 0 || bb < 0 || ba == bb)
            u = std::max(ba, bb);
        else if (std::abs(ba - bb) == 1)
            u = cut_unit(std::min(ba, bb));
        else
            u = tail_unit;
        ctx.unit_of[i] = u;
        ++count[u];
    }
    BandLayout& L = ctx.bands;
    L.unit.assign(n_units + 1, 0);
    for (int u = 0; u < n_units; ++u) L.unit[u + 1] = L.unit[u] + count[u];
    L.phase = {0, P, P + n_even, n_units - 1};
    L.tail = L.unit[tail_unit];
    ctx.scratch.resize(nc);
    std::vector<int> at(L.unit.begin(), L.unit.end() - 1);
    for (int i = 0; i < nc; ++i) ctx.scratch[at[ctx.unit_of[i]]++] = order[i];
    // each unit interleaved (consecutive local solves rarely share a body, as in the interleave)
    order.resize(nc);
    for (int u = 0; u < n_units; ++u) {
        const int s0 = L.unit[u], len = L.unit[u + 1] - s0, m = (len + 1) / 2;
        int k = s0;
        for (int i = 0; i < m; ++i) {
            order[k++] = ctx.scratch[s0 + i];
            if (i + m < len) order[k++] = ctx.scratch[s0 + i + m];
        }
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
    const NsgsSettings settings{cfg.tol, cfg.max_sweeps, cfg.min_sweeps, cfg.acceleration};
    NsgsResult r;
    if (cfg.order == RCD_ORDER_BANDED) {
        for (HotRow& h : ctx.hot) h.still = (still(state[h.a]) ? 1 : 0) | (still(state[h.b]) ? 2 : 0);
        ctx.contrib.resize(ctx.bands.unit.size() * 2);
        BandedRows rows{ctx.hot.data(), nc, state.data(), static_cast<int>(state.size()), ctx.mom_prev.data()};
        double* terms = ctx.contrib.data();
        const BandLayout& layout = ctx.bands;
#ifdef ROCKCD_OPENMP
        if (threads > 1 && layout.tail > 0) {
            const size_t half = 2 * (layout.unit.size() - 1);
            ctx.contrib.resize(2 * half);
            terms = ctx.contrib.data();
#pragma omp parallel num_threads(threads)
            {
                TeamRows team{rows, omp_get_thread_num(), omp_get_num_threads()};
                int sweep_no = 0;
                const NsgsResult mine = nsgs_with(team, settings, [&](auto mode, double beta, double& num, double& den) {
                    team_sweep<decltype(mode)::value>(team, layout, beta, terms + half * (sweep_no++ % 2), num, den);
                });
                if (team.t == 0) r = mine;
            }
        } else
#endif
        {
            r = nsgs_with(rows, settings, [&](auto mode, double beta, double& num, double& den) {
                banded_sweep<decltype(mode)::value>(rows, layout, beta, terms, num, den);
            });
        }
    } else {
        BodyRows rows{ctx.hot.data(), nc, state.data(), static_cast<int>(state.size()), ctx.mom_prev.data()};
        r = nsgs(rows, settings);
    }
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
