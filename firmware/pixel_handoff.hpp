#pragma once
// The hand-back of a pooled picture between threads, told to ThreadSanitizer.
//
// The render thread renders the avatar into pooled pictures (Daemon::freeFrame); the output
// thread (JPEG, display) and the video recorder's thread read them and then drop their reference.
// The render thread renders into a picture again, or frees it, once OpenCV's reference count
// says it holds it alone. The count's atomic read-modify-writes order the other threads' reads
// before that reuse, but in OpenCV 4.6 they run inside libopencv_core (cv::Mat::release and
// ~Mat are not inline), which Debian does not build with -fsanitize=thread: TSan does not see the
// order and reports the reuse (or the free) as a race with the last read.
//
// So the order is also stated where TSan sees it: a thread done reading a picture's pixels calls
// donePixels() before it drops its reference, and the thread that holds a picture alone calls
// takePixelsBack() before it writes into or frees it. Outside a TSan build both are empty.
// Both may be called from any thread, on any picture (an empty one is ignored); neither keeps a
// reference nor touches the pixels.
//
// The camera's picture, tracked on the processing thread and then read by the render thread,
// needs neither: the processing thread moves its only reference into the render job, so the
// last reference always goes on a thread that every reader handed the picture to through a
// queue (the render thread; or the processing thread itself when the full queue drops the job
// unread), an order TSan sees. Keeping a reference past the hand-off would break that.

#include <opencv2/core/mat.hpp>

#if defined(__SANITIZE_THREAD__)
#include <sanitizer/tsan_interface.h>
#endif

namespace ftd::firmware {

inline void donePixels([[maybe_unused]] const cv::Mat &picture) {
#if defined(__SANITIZE_THREAD__)
    if (picture.u) __tsan_release(picture.u);
#endif
}

inline void takePixelsBack([[maybe_unused]] const cv::Mat &picture) {
#if defined(__SANITIZE_THREAD__)
    if (picture.u) __tsan_acquire(picture.u);
#endif
}

}  // namespace ftd::firmware
