// collide.cpp: separating-axis test and reference-face clipping between two
// convex, counter-clockwise polygons (no rounding radius).
//
// 1. For each edge of A, the separation of B along that edge's outward
//    normal is min over B's vertices of n . (v - a_edge); the largest such
//    value over A's edges is A's best axis. Same for B against A.
// 2. The polygon with the larger separation (A preferred within a small
//    tolerance, for temporal coherence) gives the reference face; the
//    incident edge is the edge of the other polygon most anti-parallel to it.
// 3. The incident edge is clipped to the reference face's side planes; each
//    remaining end whose separation is below the alert distance becomes a
//    contact point, placed midway between the two surfaces.
#include "collide.h"

namespace rcd {

namespace {

inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
inline Vec2 outward(const Vec2& e) { return Vec2(e.y(), -e.x()).normalized(); }

// largest separation of polygon b along the edge normals of polygon a
double max_separation(const PolyView& a, const PolyView& b, int& edge) {
    double best = -1e300;
    edge = 0;
    for (int i = 0; i < a.n; ++i) {
        const Vec2& v1 = a.v[i];
        const Vec2 n = outward(a.v[(i + 1) % a.n] - v1);
        double s = 1e300;
        for (int j = 0; j < b.n; ++j) s = std::min(s, n.dot(b.v[j] - v1));
        if (s > best) {
            best = s;
            edge = i;
        }
    }
    return best;
}

}  // namespace

void collide_polygons(const PolyView& a, const PolyView& b, double alert, Manifold& out) {
    out.n = 0;
    int ea = 0, eb = 0;
    const double sa = max_separation(a, b, ea);
    if (sa > alert) return;
    const double sb = max_separation(b, a, eb);
    if (sb > alert) return;

    // reference face: A unless B separates clearly more
    double size = 0.0;
    for (int i = 0; i < a.n; ++i) size = std::max(size, (a.v[i] - a.v[0]).norm());
    const double k_tol = 1e-3 * size;
    const bool flip = sb > sa + k_tol;
    const PolyView& ref = flip ? b : a;
    const PolyView& inc = flip ? a : b;
    const int er = flip ? eb : ea;

    const Vec2 r1 = ref.v[er];
    const Vec2 r2 = ref.v[(er + 1) % ref.n];
    const Vec2 tangent = (r2 - r1).normalized();
    const Vec2 normal = outward(r2 - r1);

    // incident edge: most anti-parallel normal
    int ei = 0;
    double best = 1e300;
    for (int i = 0; i < inc.n; ++i) {
        const double d = normal.dot(outward(inc.v[(i + 1) % inc.n] - inc.v[i]));
        if (d < best) {
            best = d;
            ei = i;
        }
    }
    Vec2 c[2] = {inc.v[ei], inc.v[(ei + 1) % inc.n]};
    uint32_t cid[2] = {static_cast<uint32_t>(ei), static_cast<uint32_t>((ei + 1) % inc.n)};

    // clip the segment c to the slab lo <= tangent.(x - r1) <= hi
    const double lo = 0.0, hi = (r2 - r1).norm();
    for (int side = 0; side < 2; ++side) {
        const double d0 = side == 0 ? tangent.dot(c[0] - r1) - lo : hi - tangent.dot(c[0] - r1);
        const double d1 = side == 0 ? tangent.dot(c[1] - r1) - lo : hi - tangent.dot(c[1] - r1);
        if (d0 < 0.0 && d1 < 0.0) return;
        if (d0 < 0.0 || d1 < 0.0) {
            const double f = d0 / (d0 - d1);
            const Vec2 x = c[0] + f * (c[1] - c[0]);
            const uint32_t clip_id = 0x100u | static_cast<uint32_t>(side);
            if (d0 < 0.0) {
                c[0] = x;
                cid[0] = clip_id;
            } else {
                c[1] = x;
                cid[1] = clip_id;
            }
        }
    }
    out.normal = flip ? Vec2(-normal) : normal;
    for (int k = 0; k < 2; ++k) {
        const double sep = normal.dot(c[k] - r1);
        if (sep > alert) continue;
        const int m = out.n++;
        out.point[m] = c[k] - 0.5 * sep * normal;
        out.gap[m] = sep;
        out.id[m] = (static_cast<uint32_t>(er) << 16) ^ (cid[k] << 1) ^ (flip ? 1u : 0u);
    }
    // a degenerate clip can give two coincident points: keep one
    if (out.n == 2 && (out.point[0] - out.point[1]).norm() < 1e-9 * (size + 1e-300)) out.n = 1;
}

}  // namespace rcd
