// c_edge.h: the one mapping from C++ failures to rcd_status at the C boundary
// (internal). Every extern "C" function that can fail runs its body through
// guarded(): nothing unwinds past the boundary, and every failure becomes a
// status and a message in the caller's buffer.
//
//   InvalidInput      -> RCD_INVALID_ARGUMENT  (the message names what is wrong)
//   NumericalFailure  -> RCD_NUMERICAL_ERROR
//   std::bad_alloc    -> RCD_INTERNAL_ERROR, "out of memory"
//   anything else     -> RCD_INTERNAL_ERROR, "internal error: ..." (a bug)
#ifndef ROCKCD_C_EDGE_H
#define ROCKCD_C_EDGE_H

#include <cstdio>
#include <exception>
#include <new>
#include <stdexcept>
#include <string>

#include "rockcd_solver.h"

namespace rcd {

struct InvalidInput : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct NumericalFailure : std::runtime_error {
    using std::runtime_error::runtime_error;
};

inline void check(bool ok, const std::string& msg) {
    if (!ok) throw InvalidInput(msg);
}

inline void write_err(char* err, size_t len, const char* msg) {
    if (err && len > 0) std::snprintf(err, len, "%s", msg);
}

template <class F>
rcd_status guarded(char* err, size_t len, F&& f) {
    try {
        write_err(err, len, "");
        return f();
    } catch (const InvalidInput& e) {
        write_err(err, len, e.what());
        return RCD_INVALID_ARGUMENT;
    } catch (const NumericalFailure& e) {
        write_err(err, len, e.what());
        return RCD_NUMERICAL_ERROR;
    } catch (const std::bad_alloc&) {
        write_err(err, len, "out of memory");
        return RCD_INTERNAL_ERROR;
    } catch (const std::exception& e) {
        write_err(err, len, (std::string("internal error: ") + e.what()).c_str());
        return RCD_INTERNAL_ERROR;
    } catch (...) {
        write_err(err, len, "internal error: unknown exception");
        return RCD_INTERNAL_ERROR;
    }
}

}  // namespace rcd

#endif  // ROCKCD_C_EDGE_H
