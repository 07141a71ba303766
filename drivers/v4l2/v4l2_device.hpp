#pragma once
// The thin layer between the V4L2 source and the kernel: the system calls it makes on a device
// node (ioctl, mmap, munmap, poll, close) and the opening and listing of nodes. The Linux
// implementation forwards to the kernel; tests put a simulated device (simulated_v4l2.hpp) in its
// place so that the real driver code runs without a camera.
//
// Calls return 0 or an errno value instead of setting errno, so results cannot be clobbered
// between the call and the check.

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/common/result.hpp"

namespace ftd::drivers {

// One open device node. The object must outlive every mapping made through it (the V4L2 source
// keeps it in a shared_ptr next to its mappings). close() ends the file descriptor; mappings stay
// valid until munmap(), as with the kernel.
// Thread-safety: calls may come from several threads (the frame-return path queues buffers
// while the capture thread polls), as the kernel allows.
class V4l2Device {
  public:
    virtual ~V4l2Device() = default;  // closes the node if still open

    // ioctl(2), retried on EINTR. Returns 0 or the errno value.
    virtual int ioctl(unsigned long request, void *arg) noexcept = 0;
    // mmap(2) of `length` bytes at `offset` (from VIDIOC_QUERYBUF), shared, read-write.
    // Returns the address, or nullptr with `error` set to the errno value.
    virtual void *mmap(std::size_t length, off_t offset, int &error) noexcept = 0;
    virtual int munmap(void *address, std::size_t length) noexcept = 0;
    // poll(2) for POLLIN/POLLPRI; `revents` is 0 when the timeout passed. Returns 0 or errno.
    virtual int poll(int timeoutMs, short &revents) noexcept = 0;
    virtual void close() noexcept = 0;
};

// Opens and lists device nodes. Thread-safe.
class V4l2System {
  public:
    virtual ~V4l2System() = default;
    // Opens a node read-write and non-blocking. Errors name the path: NotFound (no such node),
    // Busy (EBUSY: a driver that allows one user), IoError otherwise (e.g. EACCES).
    virtual Result<std::shared_ptr<V4l2Device>> open(const std::string &path) = 0;
    // The video nodes present ("/dev/video0", "/dev/video1", ...), in numeric order.
    virtual std::vector<std::string> listDevices() = 0;
};

// The kernel's V4L2, with nodes looked up as DIR/video<N> (DIR is /dev unless a test says so).
std::shared_ptr<V4l2System> makeLinuxV4l2System(std::string deviceDir = "/dev");

}  // namespace ftd::drivers
