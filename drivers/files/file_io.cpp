#include "drivers/files/file_io.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <vector>

namespace ftd::drivers {

namespace {
struct Fd {
    int fd = -1;
    ~Fd() {
        if (fd >= 0) ::close(fd);
    }
};

Error stalled(const std::string &path, std::chrono::milliseconds stall) {
    return makeError(ErrorCode::Timeout,
                     path + ": no data within " + std::to_string(stall.count()) +
                         " ms (it is a pipe or a device, not a file; the limit is fixed: give a "
                         "file)");
}

// Opens without blocking: open() of a FIFO that has no writer would wait for one for ever.
Result<void> openNonBlocking(const std::string &path, Fd &f, struct stat &st) {
    f.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (f.fd < 0) {
        const int e = errno;
        return makeError(e == ENOENT ? ErrorCode::NotFound : ErrorCode::IoError,
                         path + ": cannot open", e);
    }
    if (::fstat(f.fd, &st) != 0) return makeError(ErrorCode::IoError, path + ": stat", errno);
    return {};
}

// Waits for bytes (or the writer's end) on a pipe or device; false when `stall` passed first.
// A FIFO opened before any writer polls as nothing at all (no POLLHUP), so it waits too.
bool waitReadable(int fd, std::chrono::milliseconds stall) {
    const auto deadline = std::chrono::steady_clock::now() + stall;
    for (;;) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) return false;
        pollfd p{fd, POLLIN, 0};
        const int n = ::poll(&p, 1, static_cast<int>(left.count()));
        if (n > 0) return true;
        if (n == 0) return false;
        if (errno != EINTR) return true;  // let read() report the failure
    }
}

}  // namespace

Result<void> waitForInput(const std::string &path, std::chrono::milliseconds stall) {
    Fd f;
    struct stat st {};
    if (auto ok = openNonBlocking(path, f, st); !ok) return ok.error();
    if (S_ISREG(st.st_mode) || S_ISDIR(st.st_mode)) return {};
    if (!waitReadable(f.fd, stall)) return stalled(path, stall);
    return {};
}

Result<std::string> readFile(const std::string &path, std::size_t maxBytes,
                             std::chrono::milliseconds stall) {
    Fd f;
    struct stat st {};
    if (auto ok = openNonBlocking(path, f, st); !ok) return ok.error();
    if (S_ISDIR(st.st_mode)) return makeError(ErrorCode::InvalidArgument, path + ": is a folder");
    const bool waits = !S_ISREG(st.st_mode);
    if (static_cast<unsigned long long>(st.st_size) > maxBytes) {
        return makeError(ErrorCode::InvalidArgument,
                         path + ": " + std::to_string(st.st_size) + " bytes is larger than the " +
                             std::to_string(maxBytes) + " allowed");
    }
    std::string out;
    out.reserve(static_cast<std::size_t>(st.st_size));
    char buf[1 << 16];
    for (;;) {
        if (waits && !waitReadable(f.fd, stall)) return stalled(path, stall);
        const ssize_t n = ::read(f.fd, buf, sizeof buf);
        if (n < 0) {
            if (errno == EINTR || errno == EAGAIN) continue;
            return makeError(ErrorCode::IoError, path + ": read failed", errno);
        }
        if (n == 0) break;
        out.append(buf, static_cast<std::size_t>(n));
        if (out.size() > maxBytes) {
            return makeError(ErrorCode::InvalidArgument, path + ": larger than allowed");
        }
    }
    return out;
}

Result<void> writeFileAtomic(const std::string &path, const std::string &bytes) {
    std::string tmpl = path + ".tmp.XXXXXX";
    std::vector<char> name(tmpl.begin(), tmpl.end());
    name.push_back('\0');
    Fd f;
    f.fd = ::mkstemp(name.data());
    if (f.fd < 0) {
        return makeError(ErrorCode::IoError, path + ": cannot create a temporary file beside it",
                         errno);
    }
    const std::string tmp(name.data());
    auto failWith = [&](const char *what) -> Error {
        const int e = errno;
        ::unlink(tmp.c_str());
        return makeError(ErrorCode::IoError, path + ": " + what, e);
    };
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(f.fd, bytes.data() + done, bytes.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            return failWith("write failed");
        }
        done += static_cast<std::size_t>(n);
    }
    if (::fchmod(f.fd, 0644) != 0) return failWith("chmod failed");
    if (::fsync(f.fd) != 0) return failWith("fsync failed");
    if (::close(f.fd) != 0) {
        f.fd = -1;
        return failWith("close failed");
    }
    f.fd = -1;
    if (::rename(tmp.c_str(), path.c_str()) != 0) return failWith("rename failed");
    return {};
}

}  // namespace ftd::drivers
