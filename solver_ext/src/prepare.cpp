// prepare.cpp: the phases before the solve. prepare: geometry at the start
// of the step, contact rows (bond points, then the broad and narrow phase of
// collide.cpp) and the laws' targets; warm_start: the free velocities and
// the impulses the sweeps start from.
#include "world.h"

namespace rcd {

// geometry at the start of the step: world polygons, their boxes grown by the alert distance
void World::update_geometry(StepContext& ctx) {
    ctx.world_verts.resize(local_verts.size());
    ctx.boxes.resize(bodies.size());
    for (size_t i = 0; i < bodies.size(); ++i) {
        const Body& b = bodies[i];
        double c, s;
        cos_sin(b.phi, c, s);
        Aabb box{Vec2(1e300, 1e300), Vec2(-1e300, -1e300)};
        for (int k = 0; k < b.nv; ++k) {
            const Vec2 p = b.x + rot(c, s, local_verts[b.v0 + k]);
            ctx.world_verts[b.v0 + k] = p;
            box.lo = box.lo.cwiseMin(p);
            box.hi = box.hi.cwiseMax(p);
        }
        box.lo.array() -= cfg.alert;
        box.hi.array() += cfg.alert;
        ctx.boxes[i] = box;
    }
}

// fill the kinematic rows of a contact from its point, normal and bodies
void World::fill_row(Contact& c, const Vec2& p) const {
    const Body& A = bodies[c.a];
    const Body& B = bodies[c.b];
    const BodyState& sa = state[c.a];
    const BodyState& sb = state[c.b];
    const Vec2 ra = p - A.x, rb = p - B.x;
    c.t = perp(c.n);
    c.p = p;
    c.cna = cross(ra, c.n);
    c.cta = cross(ra, c.t);
    c.cnb = cross(rb, c.n);
    c.ctb = cross(rb, c.t);
    auto fill = [](const BodyState& s, const Vec2& d, double cr, double* j) {
        j[0] = s.axx * d.x() + s.axy * d.y();
        j[1] = s.axy * d.x() + s.ayy * d.y();
        j[2] = s.inv_i * cr;
    };
    fill(sa, c.n, c.cna, c.ja_n);
    fill(sa, c.t, c.cta, c.ja_t);
    fill(sb, c.n, c.cnb, c.jb_n);
    fill(sb, c.t, c.ctb, c.jb_t);
    // W = J_a M_a^-1 J_a^T + J_b M_b^-1 J_b^T
    c.wnn = c.n.x() * (c.ja_n[0] + c.jb_n[0]) + c.n.y() * (c.ja_n[1] + c.jb_n[1]) +
            c.cna * c.ja_n[2] + c.cnb * c.jb_n[2];
    c.wnt = c.t.x() * (c.ja_n[0] + c.jb_n[0]) + c.t.y() * (c.ja_n[1] + c.jb_n[1]) +
            c.cta * c.ja_n[2] + c.ctb * c.jb_n[2];
    c.wtt = c.t.x() * (c.ja_t[0] + c.jb_t[0]) + c.t.y() * (c.ja_t[1] + c.jb_t[1]) +
            c.cta * c.ja_t[2] + c.ctb * c.jb_t[2];
    // a body that moves along one axis only (driven) makes W rank 1 with a
    // fixed partner: a tiny diagonal shift keeps the 2x2 solve regular and
    // picks the minimum-norm impulse in the blocked direction
    const double reg = 1e-12 * (c.wnn + c.wtt);
    c.wnn += reg;
    c.wtt += reg;
    c.idet = 1.0 / (c.wnn * c.wtt - c.wnt * c.wnt);
}

// ---- phase 1: prepare: the rows (bond points, then detected contacts) ------
void World::prepare(StepContext& ctx) {
    update_geometry(ctx);
    std::vector<Contact>& contacts = ctx.contacts;
    contacts.clear();
    const double h = ctx.h, beta = cfg.gap_correction;
    for (size_t k = 0; k < bonds.size(); ++k) {
        BondPoint& bp = bonds[k];
        if (iface_alive[bp.iface] == 0) continue;  // retired interface
        const Body& A = bodies[bp.a];
        const Body& B = bodies[bp.b];
        double ca, sa, cb, sb;
        cos_sin(A.phi, ca, sa);
        cos_sin(B.phi, cb, sb);
        const Vec2 xa = A.x + rot(ca, sa, bp.la), xb = B.x + rot(cb, sb, bp.lb);
        Vec2 n = rot(ca, sa, bp.na) - rot(cb, sb, bp.nb);
        n.normalize();
        Contact c{};
        c.a = bp.a;
        c.b = bp.b;
        c.bond = static_cast<int>(k);
        c.n = n;
        fill_row(c, 0.5 * (xa + xb));
        const Vec2 d = xb - xa;
        const double g = d.dot(n), s = d.dot(perp(n));
        c.gap = g;
        if (bp.state == RCD_BOND_INTACT) {
            c.A = cfg.cn * bp.share * h * limit_left(cfg, bp.g_n);   // at this step's opening and slip
            c.T0 = cfg.ct * bp.share * h * limit_left(cfg, bp.g_t);
            c.muT = cfg.mohr_coulomb ? cfg.mu : 0.0;
            c.bn = -beta * (g - bp.g_ref) / h;
            c.bt = -beta * (s - bp.s_ref) / h;
        } else {
            set_unilateral(c, g, cfg.mu, ctx);
        }
        // warm start; extrapolated: the linear extrapolation of the last two steps' impulses
        const bool ex = cfg.warm_start == RCD_WARM_EXTRAPOLATED;
        c.rn = cfg.warm_start ? bp.rn + (ex ? bp.rn - bp.rn_prev : 0.0) : 0.0;
        c.rt = cfg.warm_start ? bp.rt + (ex ? bp.rt - bp.rt_prev : 0.0) : 0.0;
        c.key = 0;
        c.status = 0;
        contacts.push_back(c);
    }
    // detected contacts between bodies without a live interface
    broad.find_pairs(ctx.boxes, movable, [this](int i, int j) { return is_bonded(i, j); }, ctx.pairs);
    Manifold m;
    for (const auto& pr : ctx.pairs) {
        const Body& A = bodies[pr.first];
        const Body& B = bodies[pr.second];
        collide_polygons(PolyView{&ctx.world_verts[A.v0], A.nv}, PolyView{&ctx.world_verts[B.v0], B.nv},
                         cfg.alert, m);
        const bool wall = A.kind != RCD_BODY_FREE || B.kind != RCD_BODY_FREE;
        for (int k = 0; k < m.n; ++k) {
            Contact c{};
            c.a = pr.first;
            c.b = pr.second;
            c.bond = -1;
            c.n = m.normal;
            fill_row(c, m.point[k]);
            c.gap = m.gap[k];
            set_unilateral(c, m.gap[k], wall ? cfg.mu_wall : cfg.mu, ctx);
            c.key = (pair_key(pr.first, pr.second) * 1000003ull) ^ m.id[k];
            c.rn = c.rt = 0.0;
            if (cfg.warm_start) {
                auto it = warm.find(c.key);
                if (it != warm.end()) {
                    c.rn = it->second.first;
                    c.rt = it->second.second;
                }
            }
            c.status = 0;
            if (usable(c)) contacts.push_back(c);
        }
    }
    for (Contact& c : contacts) rel_vel(c, c.un0, c.ut0);  // u- (before free velocities)
}

void World::set_unilateral(Contact& c, double g, double mu, const StepContext& ctx) const {
    double un, ut;
    rel_vel(c, un, ut);
    const double g_pred = g + ctx.h * (1.0 - ctx.theta) * un;
    c.A = 0.0;
    c.T0 = 0.0;
    c.muT = mu;
    c.bn = g_pred > 0.0 ? -g_pred / (ctx.h * ctx.theta) : -cfg.gap_correction * std::min(g, 0.0) / ctx.h;
    c.bt = 0.0;
}

// ---- phase 2: warm start: free velocities, then the rows' starting impulses --
void World::warm_start(StepContext& ctx) {
    const double h = ctx.h;
    for (size_t i = 0; i < bodies.size(); ++i) {
        const Body& b = bodies[i];
        BodyState& s = state[i];
        if (b.kind == RCD_BODY_FIXED) continue;
        if (b.kind == RCD_BODY_DRIVEN && cfg.drive_mode == RCD_DRIVE_VELOCITY) {
            s.v = drive_dir * drive_speed(time + h);
            s.w = 0.0;
            continue;
        }
        Vec2 f = b.mass * Vec2(cfg.gravity[0], cfg.gravity[1]);
        if (b.kind == RCD_BODY_DRIVEN) f += drive_dir * applied_force(ctx.t_mid);
        s.v.x() += h * (s.axx * f.x() + s.axy * f.y());
        s.v.y() += h * (s.axy * f.x() + s.ayy * f.y());
    }
    ctx.free_state = state;  // v_free, for rcd_world_get_problem
    for (Contact& c : ctx.contacts) {
        c.rn0 = c.rn;  // the warm start, for rcd_world_get_problem
        c.rt0 = c.rt;
        apply(c, c.rn, c.rt);
    }
}

}  // namespace rcd
