// comp — OpenEXRCore's error details, for messages. OpenEXRCore reports what went wrong
// through a context's error callback; remember_core_error keeps the last report per thread
// so that an IoError can say more than the error code. Shared by the fast reader
// (exr_io.cpp) and the ZIP writer (exr_write_zip.cpp).
#pragma once

#include <openexr.h>

#include <string>

namespace comp::exr {

inline thread_local std::string last_core_message;

// An exr_context_initializer_t's error_handler_fn.
inline void remember_core_error(exr_const_context_t, exr_result_t code, const char* msg) {
    last_core_message = std::string(exr_get_error_code_as_string(code)) + ": " + (msg ? msg : "");
}

// The last report on this thread (then forgotten), or rv's default message when there is none.
inline std::string core_error(exr_result_t rv) {
    std::string m = last_core_message.empty() ? exr_get_default_error_message(rv) : last_core_message;
    last_core_message.clear();
    return m;
}

}  // namespace comp::exr
