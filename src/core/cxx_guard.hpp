/* cxx_guard.hpp — the one catch-and-map helper for the C++ adapters (src/cv/, src/linalg/): runs `body` (which
 * returns a pcanbnn_status_t) and turns any exception into a status with a detail, so that no exception ever
 * crosses the C boundary. `library` names the library in the detail ("OpenCV", "Eigen"). */
#ifndef PCANBNN_CXX_GUARD_HPP
#define PCANBNN_CXX_GUARD_HPP

#include <exception>
#include <new>
#include <utility>

#include "core/error.h"

template <typename F> pcanbnn_status_t cxx_guard(const char *library, const char *what, F &&body)
{
    try {
        return std::forward<F>(body)();
    } catch (const std::bad_alloc &) {
        return err_set(PCANBNN_ERR_OUT_OF_MEMORY, "%s: out of memory", what);
    } catch (const std::exception &e) { /* cv::Exception derives from std::exception */
        return err_set(PCANBNN_ERR_BACKEND, "%s: %s: %s", what, library, e.what());
    } catch (...) {
        return err_set(PCANBNN_ERR_BACKEND, "%s: unknown C++ exception", what);
    }
}

#endif
