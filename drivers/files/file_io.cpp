#include "drivers/files/file_io.hpp"

#include <fcntl.h>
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
}  // namespace

Result<std::string> readFile(const std::string &path, std::size_t maxBytes) {
    Fd f;
    f.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (f.fd < 0) {
        const int e = errno;
        return makeError(e == ENOENT ? ErrorCode::NotFound : ErrorCode::IoError,
                         path + ": cannot open", e);
    }
    struct stat st {};
    if (::fstat(f.fd, &st) != 0) return makeError(ErrorCode::IoError, path + ": stat", errno);
    if (S_ISDIR(st.st_mode)) return makeError(ErrorCode::InvalidArgument, path + ": is a folder");
    if (static_cast<unsigned long long>(st.st_size) > maxBytes) {
        return makeError(ErrorCode::InvalidArgument,
                         path + ": " + std::to_string(st.st_size) + " bytes is larger than the " +
                             std::to_string(maxBytes) + " allowed");
    }
    std::string out;
    out.reserve(static_cast<std::size_t>(st.st_size));
    char buf[1 << 16];
    for (;;) {
        const ssize_t n = ::read(f.fd, buf, sizeof buf);
        if (n < 0) {
            if (errno == EINTR) continue;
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
