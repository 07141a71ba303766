#pragma once
// The fault-injection spec: what a FaultySource does to the frames of the source it wraps.
//
// Grammar (items separated by commas; spaces around items are ignored; "" means no faults):
//
//   drop=P            each frame is lost with probability P (0..1)
//   drop@N            frame N is lost
//   dup=P             each frame is delivered twice with probability P
//   dup@N             frame N is delivered twice (same sequence number and time stamp)
//   stall=T@N         before frame N the source goes silent for T (nextFrame() times out)
//   disconnect=N+B    when frame N is due the source is unplugged (Disconnected); it can be
//                     started again B later
//   corrupt@N         frame N arrives at half the negotiated width and height (BGR24)
//   truncate@N        frame N arrives with half its bytes (its conversion fails)
//   seed=S            seeds the random draws of drop= and dup= (default 1: runs repeat exactly)
//
//   N  a frame index: frames pulled from the wrapped source since the injector was made, from 0
//   T  a duration: milliseconds ("500" or "500ms") or seconds ("2s"); at most 1000000s
//   B  a duration as T, or frames ("50f"): that many frame periods at the negotiated rate
//
// Items that take @N may be repeated (drop@3,drop@7). Example: drop=0.1,stall=500@120,
// disconnect=300+50f,corrupt@40. Errors name the item and the part at fault:
//   faults: 'stall=abc@3': 'stall' expects a duration (500, 500ms or 2s), got 'abc'
//
// A plain value; thread-safe as values are.

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/result.hpp"

namespace ftd::drivers {

struct FaultSpec {
    struct Stall {
        std::chrono::milliseconds duration{0};
        std::int64_t atFrame = 0;
    };
    struct Disconnect {
        std::int64_t afterFrames = 0;
        std::int64_t backAfterFrames = -1;       // set when B was given in frames
        std::chrono::milliseconds backAfter{0};  // set otherwise
    };

    double dropProbability = 0;
    std::vector<std::int64_t> dropAt;
    double duplicateProbability = 0;
    std::vector<std::int64_t> duplicateAt;
    std::vector<Stall> stalls;
    std::vector<Disconnect> disconnects;
    std::vector<std::int64_t> corruptAt;
    std::vector<std::int64_t> truncateAt;
    std::uint64_t seed = 1;

    bool empty() const noexcept;
    std::string toString() const;  // canonical text; parses back to an equal spec
};

// InvalidArgument "faults: 'ITEM': reason" for a bad item.
Result<FaultSpec> parseFaultSpec(std::string_view text);

}  // namespace ftd::drivers
