// The kernel side of V4l2Device / V4l2System: plain system calls.
#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "drivers/v4l2/v4l2_device.hpp"

namespace ftd::drivers {

namespace {

class LinuxV4l2Device final : public V4l2Device {
  public:
    explicit LinuxV4l2Device(int fd) : fd_(fd) {}
    ~LinuxV4l2Device() override { close(); }

    int ioctl(unsigned long request, void *arg) noexcept override {
        const int fd = fd_;
        if (fd < 0) return EBADF;
        for (;;) {
            if (::ioctl(fd, request, arg) != -1) return 0;
            if (errno != EINTR) return errno;
        }
    }

    void *mmap(std::size_t length, off_t offset, int &error) noexcept override {
        const int fd = fd_;
        if (fd < 0) {
            error = EBADF;
            return nullptr;
        }
        void *p = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, offset);
        if (p == MAP_FAILED) {
            error = errno;
            return nullptr;
        }
        error = 0;
        return p;
    }

    int munmap(void *address, std::size_t length) noexcept override {
        return ::munmap(address, length) == 0 ? 0 : errno;
    }

    int poll(int timeoutMs, short &revents) noexcept override {
        revents = 0;
        const int fd = fd_;
        if (fd < 0) return EBADF;
        pollfd p{fd, POLLIN | POLLPRI, 0};
        for (;;) {
            const int n = ::poll(&p, 1, timeoutMs);
            if (n >= 0) {
                revents = n > 0 ? p.revents : 0;
                return 0;
            }
            if (errno != EINTR) return errno;
        }
    }

    void close() noexcept override {
        const int fd = fd_.exchange(-1);
        if (fd >= 0) ::close(fd);
    }

  private:
    std::atomic<int> fd_;
};

// "video12" -> 12; -1 for other names.
long videoNumber(const char *name) {
    if (std::strncmp(name, "video", 5) != 0 || name[5] == '\0') return -1;
    char *end = nullptr;
    const long n = std::strtol(name + 5, &end, 10);
    return *end == '\0' && n >= 0 ? n : -1;
}

class LinuxV4l2System final : public V4l2System {
  public:
    explicit LinuxV4l2System(std::string dir) : dir_(std::move(dir)) {}

    Result<std::shared_ptr<V4l2Device>> open(const std::string &path) override {
        const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
        if (fd < 0) {
            const int e = errno;
            if (e == ENOENT || e == ENXIO || e == ENODEV)
                return makeError(ErrorCode::NotFound, path + ": no such video device", e);
            if (e == EBUSY)
                return makeError(ErrorCode::Busy, path + ": busy (used by another program)", e);
            if (e == EACCES)
                return makeError(ErrorCode::IoError,
                                 path + ": permission denied (is the user in group 'video'?)", e);
            return makeError(ErrorCode::IoError, path + ": cannot open", e);
        }
        return std::shared_ptr<V4l2Device>(std::make_shared<LinuxV4l2Device>(fd));
    }

    std::vector<std::string> listDevices() override {
        std::vector<std::pair<long, std::string>> found;
        if (DIR *d = ::opendir(dir_.c_str())) {
            while (const dirent *e = ::readdir(d)) {
                const long n = videoNumber(e->d_name);
                if (n >= 0) found.emplace_back(n, dir_ + "/" + e->d_name);
            }
            ::closedir(d);
        }
        std::sort(found.begin(), found.end());
        std::vector<std::string> paths;
        for (auto &f : found) paths.push_back(std::move(f.second));
        return paths;
    }

  private:
    std::string dir_;
};

}  // namespace

std::shared_ptr<V4l2System> makeLinuxV4l2System(std::string deviceDir) {
    return std::make_shared<LinuxV4l2System>(std::move(deviceDir));
}

}  // namespace ftd::drivers
