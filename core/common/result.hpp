#pragma once
// Result<T>: the value of a call that can fail on the per-frame path or at a driver boundary,
// or the Error saying why. It is an expected-like type (C++17 has no std::expected).
//
// Thread-safety: a Result is a plain value; distinct objects may be used from distinct threads.
// Accessing value() on an error, or error() on a value, is a bug and aborts (it is not a way to
// validate input: check ok() first).

#include <cerrno>
#include <cstdlib>
#include <string>
#include <utility>
#include <variant>

namespace ftd {

enum class ErrorCode {
    InvalidArgument,  // the caller passed something out of contract (a bad value, a bad URI)
    ParseError,       // malformed input text or bytes (a .fap line, a model file)
    NotFound,         // a file, device or face that is not there
    Unsupported,      // a format or feature the implementation does not handle
    Busy,             // a device in use by someone else
    Timeout,          // nothing arrived in time; retrying may help
    Disconnected,     // the device went away (ENODEV); reopening may help
    IoError,          // a system call failed; errnoValue says which way
    Degenerate,       // geometry that cannot be used (zero distances, flipped triangles)
    Internal,         // a bug or an exception caught at the core boundary
};

const char *toString(ErrorCode code) noexcept;

struct Error {
    ErrorCode code = ErrorCode::Internal;
    std::string message;  // one line, naming the file, key or value at fault
    int errnoValue = 0;   // errno of the failing system call, 0 when not from one

    std::string describe() const;  // "<code>: <message>[ (errno N: strerror)]"
};

inline Error makeError(ErrorCode code, std::string message, int errnoValue = 0) {
    return Error{code, std::move(message), errnoValue};
}

template <typename T>
class [[nodiscard]] Result {
public:
    Result(T value) : v_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit by design
    Result(Error error) : v_(std::in_place_index<1>, std::move(error)) {}  // NOLINT

    bool ok() const noexcept { return v_.index() == 0; }
    explicit operator bool() const noexcept { return ok(); }

    T &value() & { check(true); return std::get<0>(v_); }
    const T &value() const & { check(true); return std::get<0>(v_); }
    T &&value() && { check(true); return std::get<0>(std::move(v_)); }
    const Error &error() const { check(false); return std::get<1>(v_); }

    T *operator->() { return &value(); }
    const T *operator->() const { return &value(); }
    T &operator*() & { return value(); }
    const T &operator*() const & { return value(); }

private:
    void check(bool wantValue) const {
        if (ok() != wantValue) std::abort();
    }
    std::variant<T, Error> v_;
};

template <>
class [[nodiscard]] Result<void> {
public:
    Result() = default;
    Result(Error error) : error_(std::move(error)), failed_(true) {}  // NOLINT

    bool ok() const noexcept { return !failed_; }
    explicit operator bool() const noexcept { return ok(); }
    const Error &error() const {
        if (!failed_) std::abort();
        return error_;
    }

private:
    Error error_;
    bool failed_ = false;
};

}  // namespace ftd
