// integrate.cpp: the phases after the solve (update_bonds: energies, bond
// states and the stored impulses; integrate: positions), and the step that
// runs every phase in order.
#include <cstdio>

#include "world.h"

namespace rcd {

// ---- phase 4: update bonds: energies, bond states, stored impulses --------
int World::update_bonds(StepContext& ctx) {
    const double h = ctx.h, th = ctx.theta;
    const std::vector<BodyState>& before = ctx.before;
    int broken_now = 0;
    warm.clear();
    double& f_driven = ctx.f_driven;
    double& f_fixed = ctx.f_fixed;
    f_driven = f_fixed = 0.0;
    ctx.n_active = 0;
    for (const int idx : ctx.order) {  // in visiting order (the sums' order)
        Contact& c = ctx.contacts[idx];
        double un1, ut1;
        rel_vel(c, un1, ut1);
        const double un = (1.0 - th) * c.un0 + th * un1;  // u^theta
        const double ut = (1.0 - th) * c.ut0 + th * ut1;
        // reactions on the platens (impulse on b is +r, on a is -r)
        const PlatenShare ps = platen_share(bodies[c.a].kind, bodies[c.b].kind);
        if (ps.any()) {
            const double f = (c.rn * c.n + c.rt * c.t).dot(drive_dir) / h;
            if (ps.driven != 0.0) f_driven += ps.driven * f;
            if (ps.fixed != 0.0) f_fixed += ps.fixed * f;
        }
        if (c.bond < 0) {
            W_fric -= c.rn * un + c.rt * ut;
            if (c.rn > 0.0) ++ctx.n_active;
            warm[c.key] = {c.rn, c.rt};
            continue;
        }
        BondPoint& bp = bonds[c.bond];
        bp.rn_prev = bp.rn;
        bp.rt_prev = bp.rt;
        bp.rn = c.rn;
        bp.rt = c.rt;
        if (bp.state != RCD_BOND_INTACT) {
            W_fric -= c.rn * un + c.rt * ut;
            if (c.rn > 0.0) ++ctx.n_active;
            continue;
        }
        W_n -= c.rn * un;
        W_t -= c.rt * ut;
        if (c.status & 1) {  // at the tensile limit: irreversible opening
            const double dg = std::max(0.0, h * un);
            bp.g_n += dg;
            bp.g_ref += dg;
        }
        if (c.status & 2) {  // at the shear limit: irreversible slip
            bp.g_t += h * std::fabs(ut);
            bp.s_ref += h * ut;
        }
        const double fn = bp.g_n / break_opening(cfg), ft = bp.g_t / break_opening(cfg);
        if (fn >= 1.0 || ft >= 1.0) {
            bp.state = fn >= ft ? RCD_BOND_BROKEN_TRACTION : RCD_BOND_BROKEN_SHEAR;
            bp.break_step = static_cast<int>(step);
            if (bp.state == RCD_BOND_BROKEN_TRACTION)
                E_n += cfg.cn * cfg.delta_c * bp.share;
            else
                E_t += cfg.ct * cfg.delta_c * bp.share;
            ++broken_now;
            --n_intact_points;
            if (--iface_alive[bp.iface] == 0) --n_intact_ifaces;
        }
    }
    // external work h f . v^theta
    for (size_t i = 0; i < bodies.size(); ++i) {
        const Body& b = bodies[i];
        if (b.kind == RCD_BODY_FIXED) continue;
        const Vec2 vth = (1.0 - th) * before[i].v + th * state[i].v;
        if (b.kind == RCD_BODY_DRIVEN && cfg.drive_mode == RCD_DRIVE_VELOCITY) {
            W_ext += f_driven * h * vth.dot(drive_dir);  // the drive balances the contacts
            continue;
        }
        Vec2 f = b.mass * Vec2(cfg.gravity[0], cfg.gravity[1]);
        if (b.kind == RCD_BODY_DRIVEN) f += drive_dir * applied_force(ctx.t_mid);
        W_ext += h * f.dot(vth);
    }
    if (broken_now) rebuild_bonded_pairs();
    return broken_now;
}

// ---- phase 5: integrate: positions ----------------------------------------
void World::integrate(const StepContext& ctx) {
    const double h = ctx.h, th = ctx.theta;
    const std::vector<BodyState>& before = ctx.before;
    for (size_t i = 0; i < bodies.size(); ++i) {
        Body& b = bodies[i];
        if (b.kind == RCD_BODY_FIXED) continue;
        b.x += h * ((1.0 - th) * before[i].v + th * state[i].v);
        b.phi += h * ((1.0 - th) * before[i].w + th * state[i].w);
    }
}

bool World::moved_too_far(StepContext& ctx) const {
    const double h = ctx.h, th = ctx.theta;
    const std::vector<BodyState>& before = ctx.before;
    for (size_t i = 0; i < bodies.size(); ++i) {
        if (bodies[i].kind == RCD_BODY_FIXED) continue;
        const Vec2 vth = (1.0 - th) * before[i].v + th * state[i].v;
        const double wth = (1.0 - th) * before[i].w + th * state[i].w;
        // the farthest any point of the body moves over the step
        const double move = h * (vth.norm() + std::fabs(wth) * radius[i]);
        if (move <= radius[i]) continue;  // also false for NaN: finite_state has ruled that out
        char buf[400];
        std::snprintf(buf, sizeof buf,
                      "the solution diverged at step %lld: body %zu (%s) moved %.3g m in one step, more than its "
                      "own size (%.3g m; speed %.3g m/s): contacts cannot follow that, and no quasi-static test "
                      "moves so; the time step or the loading rate is too large for this scene",
                      static_cast<long long>(step + 1), i,
                      bodies[i].kind == RCD_BODY_DRIVEN ? "the driven platen" : "a cell", move, radius[i],
                      move / h);
        ctx.failure = buf;
        return true;
    }
    return false;
}

bool World::rigid_bond_compressed(StepContext& ctx) const {
    for (const Contact& c : ctx.contacts) {
        if (c.bond < 0 || usable(c)) continue;  // a bond row with no free body
        double un, ut;
        rel_vel(c, un, ut);  // what every impulse leaves it: neither body moves under one
        if (un < c.bn) {
            ctx.failure = "bond point " + std::to_string(c.bond) + " joins a fixed body and the velocity-driven platen, "
                      "which the drive presses together at step " + std::to_string(step) +
                      ": no finite impulse stops a prescribed motion (bond a free body to the platen, or "
                      "use force drive)";
            return true;
        }
    }
    return false;
}

// one Moreau–Jean step, its phases in order; false on a numerical failure (the world
// restored to the start of the step; ctx.failure may say why)
bool World::do_step(StepContext& ctx, rcd_step_stats& st) {
    ctx.h = cfg.h;
    ctx.theta = cfg.theta;
    ctx.t_mid = time + cfg.theta * cfg.h;
    ctx.f_applied = applied_force(ctx.t_mid);
    ctx.failure.clear();
    ctx.before = state;
    ctx.saved = bodies;
    prepare(ctx);
    warm_start(ctx);
    bool failed = rigid_bond_compressed(ctx);
    if (!failed) {
        solve(ctx, st);
        failed = !finite_state() || moved_too_far(ctx);
    }
    if (failed) {
        state = ctx.before;
        bodies = ctx.saved;
        return false;
    }
    st.n_broken = update_bonds(ctx);
    integrate(ctx);
    ++step;
    time += cfg.h;
    return true;
}

}  // namespace rcd
