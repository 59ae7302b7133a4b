// collide.h: contact detection between convex polygons (internal to the solver).
//
// Broad phase: a uniform grid sized on the largest small body, plus a direct
// test of every "large" body (the platens) against all others, so the cost
// grows about linearly with the number of cells. Narrow phase: separating
// axis test and reference-face clipping between two convex polygons, giving
// at most two contact points (an edge-edge contact gives its two ends, as in
// LMGC90's polygon contactor).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace rcd {

using Vec2 = Eigen::Vector2d;

struct Aabb {
    Vec2 lo, hi;
};

// One contact point between polygons a and b found by the narrow phase.
struct Manifold {
    int n = 0;          // 0, 1 or 2 points
    Vec2 normal;        // from a to b
    Vec2 point[2];      // world [m], midway between the two surfaces
    double gap[2];      // signed separation [m] (< 0: overlap)
    uint32_t id[2];     // feature key (reference edge, incident vertex, flip)
};

// World-frame polygon view: verts[0..n) counter-clockwise.
struct PolyView {
    const Vec2* v;
    int n;
};

// Narrow phase; points farther apart than `alert` are dropped.
void collide_polygons(const PolyView& a, const PolyView& b, double alert, Manifold& out);

// Broad phase: candidate pairs (i < j), sorted, whose boxes (already grown
// by the alert distance) overlap. `skip(i, j)` excludes pairs (bonded ones).
class BroadPhase {
public:
    template <class Skip>
    void find_pairs(const std::vector<Aabb>& boxes, const std::vector<uint8_t>& movable,
                    Skip skip, std::vector<std::pair<int, int>>& pairs);

private:
    std::vector<int> small_, large_;
    std::vector<std::pair<int64_t, int>> keyed_;
    std::vector<int64_t> cx_, cy_;            // cell of each small body
    std::vector<int> start_, fill_, in_cell_;  // dense grid: bodies by cell (CSR)
};

inline bool overlap(const Aabb& a, const Aabb& b) {
    return a.lo.x() <= b.hi.x() && b.lo.x() <= a.hi.x() && a.lo.y() <= b.hi.y() &&
           b.lo.y() <= a.hi.y();
}

template <class Skip>
void BroadPhase::find_pairs(const std::vector<Aabb>& boxes, const std::vector<uint8_t>& movable,
                            Skip skip, std::vector<std::pair<int, int>>& pairs) {
    pairs.clear();
    const int n = static_cast<int>(boxes.size());
    if (n < 2) return;
    // size the grid on the median box extent; boxes much larger are "large"
    std::vector<double> ext(n);
    for (int i = 0; i < n; ++i) ext[i] = (boxes[i].hi - boxes[i].lo).maxCoeff();
    std::vector<double> sorted = ext;
    std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
    const double median = sorted[n / 2];
    small_.clear();
    large_.clear();
    double cell = 0.0;
    for (int i = 0; i < n; ++i) {
        if (ext[i] > 4.0 * median) {
            large_.push_back(i);
        } else {
            small_.push_back(i);
            cell = std::max(cell, ext[i]);
        }
    }
    if (cell <= 0.0) cell = 1.0;
    // the cell of each small body's box's lower corner
    const size_t ns = small_.size();
    cx_.resize(ns);
    cy_.resize(ns);
    int64_t x0 = 0, x1 = -1, y0 = 0, y1 = -1;
    for (size_t s = 0; s < ns; ++s) {
        const int i = small_[s];
        cx_[s] = static_cast<int64_t>(std::floor(boxes[i].lo.x() / cell));
        cy_[s] = static_cast<int64_t>(std::floor(boxes[i].lo.y() / cell));
        if (s == 0 || cx_[s] < x0) x0 = cx_[s];
        if (s == 0 || cx_[s] > x1) x1 = cx_[s];
        if (s == 0 || cy_[s] < y0) y0 = cy_[s];
        if (s == 0 || cy_[s] > y1) y1 = cy_[s];
    }
    auto emit = [&](int i, int j) {
        if (i == j) return;
        if (i > j) std::swap(i, j);
        if (!movable[i] && !movable[j]) return;
        if (!overlap(boxes[i], boxes[j]) || skip(i, j)) return;
        pairs.push_back({i, j});
    };
    // a box spans at most two cells per axis, so neighbours lie in the 3x3
    // block around its cell; the same candidates either way below
    const int64_t W = x1 - x0 + 3, H = y1 - y0 + 3;  // a margin of one cell
    if (ns > 0 && W <= (1 << 20) && H <= (1 << 20) && W * H <= 4 * static_cast<int64_t>(ns) + 1024) {
        // dense grid (a compact assembly): the bodies counting-sorted by cell,
        // the three cells of a row of the block one range of the sort
        start_.assign(static_cast<size_t>(W * H) + 1, 0);
        auto at = [&](size_t s) { return static_cast<size_t>((cy_[s] - y0 + 1) * W + (cx_[s] - x0 + 1)); };
        for (size_t s = 0; s < ns; ++s) ++start_[at(s) + 1];
        for (size_t c = 0; c + 1 < start_.size(); ++c) start_[c + 1] += start_[c];
        in_cell_.resize(ns);
        fill_.assign(start_.begin(), start_.end() - 1);
        for (size_t s = 0; s < ns; ++s) in_cell_[fill_[at(s)]++] = small_[s];
        for (size_t s = 0; s < ns; ++s) {
            const int i = small_[s];
            const size_t c = at(s);
            for (int64_t dy = -1; dy <= 1; ++dy) {
                const size_t row = static_cast<size_t>(static_cast<int64_t>(c) + dy * W);
                for (int k = start_[row - 1], e = start_[row + 2]; k < e; ++k)
                    if (in_cell_[k] > i) emit(i, in_cell_[k]);
            }
        }
    } else {
        // sparse: the bodies sorted by cell key, one search per column of the
        // block (its three cells have consecutive keys unless iy's low 32 bits
        // wrap)
        keyed_.clear();
        auto key = [](int64_t ix, int64_t iy) {
            return static_cast<int64_t>((static_cast<uint64_t>(ix) << 32) ^
                                        (static_cast<uint64_t>(iy) & 0xffffffffu));
        };
        for (size_t s = 0; s < ns; ++s) keyed_.push_back({key(cx_[s], cy_[s]), small_[s]});
        std::sort(keyed_.begin(), keyed_.end());
        for (size_t s = 0; s < ns; ++s) {
            const int i = small_[s];
            const int64_t ix = cx_[s], iy = cy_[s];
            const bool wraps = static_cast<uint32_t>(iy - 1) > 0xfffffffdu;
            for (int64_t dx = -1; dx <= 1; ++dx) {
                for (int64_t dy = -1; dy <= 1; dy += wraps ? 1 : 3) {
                    const int64_t k0 = key(ix + dx, iy + dy), k1 = wraps ? k0 : k0 + 2;
                    auto it = std::lower_bound(keyed_.begin(), keyed_.end(), std::make_pair(k0, -1));
                    for (; it != keyed_.end() && it->first <= k1; ++it)
                        if (it->second > i) emit(i, it->second);
                }
            }
        }
    }
    for (int L : large_)
        for (int j = 0; j < n; ++j)
            if (j != L && !(ext[j] > 4.0 * median && j < L)) emit(L, j);
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
}

}  // namespace rcd
