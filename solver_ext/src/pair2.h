// pair2.h: two doubles, one per lane (internal to the solver).
#ifndef ROCKCD_PAIR2_H
#define ROCKCD_PAIR2_H

#include <cstring>

namespace rcd {

// Two doubles, one per lane, each lane the same IEEE operation as the scalar
// code it replaces: SSE2 on x86-64 (GCC/Clang vector extension), a plain
// pair elsewhere (or with -DROCKCD_SCALAR_PAIRS, to check that both give
// the same numbers). The NSGS sweep (nsgs.h) does its 2-vectors
// (n and t components, x and y velocities, the (rn, rt) impulse) in one
// instruction per operation; every lane keeps the scalar order of
// operations, so the results are the same to the bit as the scalar code's.
#if defined(__GNUC__) && !defined(ROCKCD_SCALAR_PAIRS)
typedef double D2 __attribute__((vector_size(16)));
inline D2 make2(double a, double b) { return D2{a, b}; }
#else
struct D2 {
    double e[2];
    double operator[](int i) const { return e[i]; }
};
inline D2 make2(double a, double b) { return D2{{a, b}}; }
inline D2 operator+(D2 x, D2 y) { return make2(x[0] + y[0], x[1] + y[1]); }
inline D2 operator-(D2 x, D2 y) { return make2(x[0] - y[0], x[1] - y[1]); }
inline D2 operator*(D2 x, D2 y) { return make2(x[0] * y[0], x[1] * y[1]); }
inline D2 operator/(D2 x, D2 y) { return make2(x[0] / y[0], x[1] / y[1]); }
#endif
inline D2 splat(double a) { return make2(a, a); }
inline D2 load2(const double* p) {
    D2 r;
    std::memcpy(&r, p, sizeof r);
    return r;
}
inline void store2(double* p, D2 v) { std::memcpy(p, &v, sizeof v); }

}  // namespace rcd

#endif  // ROCKCD_PAIR2_H
