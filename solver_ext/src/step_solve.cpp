// step_solve.cpp: the contact problem of a step: the visiting order, NSGS
// on compact hot rows, or the Newton method of active_set.cpp with its NSGS
// fallback.
#include "world.h"
#include "local_law.h"  // solve_local: the exact 2x2 solve

namespace rcd {

// ---- phase 4: the contact problem (NSGS or the Newton method) ------------
void World::solve(rcd_step_stats& st) {
    order_rows();
    st.n_contacts = static_cast<int>(contacts.size());
    st.fallback = 0;
    st.residual = 0.0;
    if (cfg.method == RCD_METHOD_NEWTON) {
        const ActiveSetResult r =
            newton.solve(contacts, dofs, n_dofs, free_state, state, cfg.h, cfg.compliance, cfg.max_iterations);
        st.residual = r.residual;
        if (r.converged) {
            st.sweeps = r.iterations;
            st.converged = 1;
            st.error = 0.0;
            last_sweeps = r.iterations;
            last_error = 0.0;
            return;
        }
        // not terminated: NSGS does the step from the warm start
        st.fallback = 1;
        for (Contact& c : contacts) c.set_n = c.set_t = 2;  // no set to start the next step from
        nsgs(st);
        st.sweeps += r.iterations;
        last_sweeps = st.sweeps;
        return;
    }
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
    }
    const double omega = cfg.omega;
    std::vector<double> dr;  // Jacobi: impulse changes of the sweep
    if (cfg.jacobi) dr.assign(2 * static_cast<size_t>(nc), 0.0);
    // the platens' force balance: rows on a driven or fixed body, with the
    // sign of their share of F_driven - F_fixed (see update_bonds_and_store)
    platen_rows.clear();
    for (int k = 0; k < nc; ++k) {
        const int ka = bodies[hot[k].a].kind, kb = bodies[hot[k].b].kind;
        const double s = (kb == RCD_BODY_DRIVEN ? -1.0 : 0.0) + (ka == RCD_BODY_DRIVEN ? 1.0 : 0.0) -
                         (kb == RCD_BODY_FIXED ? 1.0 : 0.0) + (ka == RCD_BODY_FIXED ? 1.0 : 0.0);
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
    double err = 0.0, bal = 0.0;
    bool conv = nc == 0;
    const bool accel_on = (cfg.anderson > 0 || cfg.momentum) && nc > 0;
    if (accel_on) accel_begin();  // Anderson or momentum: anderson.cpp
    while (!conv && sweep < cfg.max_sweeps) {
        double num = 0.0, den = 0.0;
        // symmetric Gauss–Seidel: every other sweep walks the rows backwards
        const bool back = cfg.symmetric && (sweep & 1);
        for (int i = 0; i < nc; ++i) {
            const int k = back ? nc - 1 - i : i;
            HotRow& c = hot[k];
            double un, ut;
            hot_rel_vel(c, un, ut);
            // q = u - W r : the contact's velocity without its own impulse
            const double qn = un - c.wnn * c.rn - c.wnt * c.rt;
            const double qt = ut - c.wnt * c.rn - c.wtt * c.rt;
            double rn = c.rn, rt = c.rt;
            c.status = solve_local(c, qn, qt, rn, rt);
            const double drn = omega * (rn - c.rn), drt = omega * (rt - c.rt);
            if (cfg.jacobi) {
                dr[2 * k] = drn;
                dr[2 * k + 1] = drt;
            } else {
                hot_apply(c, drn, drt);
            }
            c.rn += drn;
            c.rt += drt;
            num += drn * (c.wnn * drn + c.wnt * drt) + drt * (c.wnt * drn + c.wtt * drt);
            den += c.rn * (c.wnn * c.rn + c.wnt * c.rt) + c.rt * (c.wnt * c.rn + c.wtt * c.rt);
        }
        if (cfg.jacobi)
            for (int k = 0; k < nc; ++k) hot_apply(hot[k], dr[2 * k], dr[2 * k + 1]);
        ++sweep;
        err = den > 0.0 ? std::sqrt(num / den) : (num > 0.0 ? INFINITY : 0.0);
        conv = sweep >= cfg.min_sweeps && err <= cfg.tol;
        if (conv && cfg.balance_tol > 0.0) conv = (bal = imbalance()) <= cfg.balance_tol;
        // the next sweep starts from the mixed iterate (symmetric: after each forward-backward pair)
        if (accel_on && !conv && sweep < cfg.max_sweeps && !(cfg.symmetric && (sweep & 1)))
            accel_after_sweep();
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
    st.residual = imbalance();  // also for a step stopped at the cap before the balance was tested
    st.n_contacts = nc;
    last_sweeps = sweep;
    last_error = err;
}

// relative velocity of a hot row from the bodies' velocities (as rel_vel)
inline void World::hot_rel_vel(const HotRow& c, double& un, double& ut) const {
    const BodyState& sa = state[c.a];
    const BodyState& sb = state[c.b];
    const double dx = sb.v.x() - sa.v.x(), dy = sb.v.y() - sa.v.y();
    un = (c.nx * dx + c.ny * dy) + c.cnb * sb.w - c.cna * sa.w;
    ut = (-c.ny * dx + c.nx * dy) + c.ctb * sb.w - c.cta * sa.w;
}

// v += M^-1 H r for a hot row: the Jacobian columns are formed from the
// bodies' inverse masses with the same arithmetic as fill_row, so the
// result is the same to the bit as with the stored ja/jb columns
inline void World::hot_apply(const HotRow& c, double drn, double drt) {
    BodyState& sa = state[c.a];
    BodyState& sb = state[c.b];
    const double tx = -c.ny, ty = c.nx;
    const double bn0 = sb.axx * c.nx + sb.axy * c.ny, bn1 = sb.axy * c.nx + sb.ayy * c.ny, bn2 = sb.inv_i * c.cnb;
    const double bt0 = sb.axx * tx + sb.axy * ty, bt1 = sb.axy * tx + sb.ayy * ty, bt2 = sb.inv_i * c.ctb;
    const double an0 = sa.axx * c.nx + sa.axy * c.ny, an1 = sa.axy * c.nx + sa.ayy * c.ny, an2 = sa.inv_i * c.cna;
    const double at0 = sa.axx * tx + sa.axy * ty, at1 = sa.axy * tx + sa.ayy * ty, at2 = sa.inv_i * c.cta;
    sb.v.x() += bn0 * drn + bt0 * drt;
    sb.v.y() += bn1 * drn + bt1 * drt;
    sb.w += bn2 * drn + bt2 * drt;
    sa.v.x() -= an0 * drn + at0 * drt;
    sa.v.y() -= an1 * drn + at1 * drt;
    sa.w -= an2 * drn + at2 * drt;
}

}  // namespace rcd
