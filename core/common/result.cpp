#include "core/common/result.hpp"

#include <cstring>

namespace ftd {

const char *toString(ErrorCode code) noexcept {
    switch (code) {
        case ErrorCode::InvalidArgument: return "invalid argument";
        case ErrorCode::ParseError: return "parse error";
        case ErrorCode::NotFound: return "not found";
        case ErrorCode::Unsupported: return "unsupported";
        case ErrorCode::Busy: return "busy";
        case ErrorCode::Timeout: return "timeout";
        case ErrorCode::Disconnected: return "disconnected";
        case ErrorCode::IoError: return "I/O error";
        case ErrorCode::Degenerate: return "degenerate";
        case ErrorCode::Internal: return "internal error";
    }
    return "unknown error";
}

std::string Error::describe() const {
    std::string s = std::string(toString(code)) + ": " + message;
    if (errnoValue != 0) {
        s += " (errno " + std::to_string(errnoValue) + ": " + std::strerror(errnoValue) + ")";
    }
    return s;
}

}  // namespace ftd
