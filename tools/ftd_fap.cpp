// ftd-fap: summarise or validate an MPEG-4 .fap file.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <limits>
#include <sstream>

#include "core/mpeg4/fap_file.hpp"
#include "drivers/files/file_io.hpp"
#include "common/cli/cli.hpp"

using namespace ftd;

static int run(int argc, char **argv) {
    cli::Parser args("ftd-fap", "[--check] FILE.fap",
                     "Prints a summary of an MPEG-4 .fap file: frame rate, frame count, the FAPs "
                     "used and the\nminimum and maximum of each. With --check, only validates "
                     "it: exit 0 when valid, 1 when not.");
    args.flag("check", "validate only; print one line and set the exit code");
    int code = 0;
    if (!args.parse(argc, argv, code)) return code;
    if (args.positionals().size() != 1) {
        std::cerr << "ftd-fap: expected one .fap file (see ftd-fap --help)\n";
        return 2;
    }
    const std::string path = args.positionals()[0];
    auto text = drivers::readFile(path);
    if (!text) {
        std::cerr << "ftd-fap: " << text.error().describe() << "\n";
        return 1;
    }
    auto seq = mpeg4::parseFap(*text, path);
    if (!seq) {
        std::cerr << "ftd-fap: " << seq.error().message << "\n";
        return 1;
    }
    if (args.isSet("check")) {
        std::cout << path << ": valid .fap " << seq->version << ", " << seq->frames.size()
                  << " frames\n";
        return 0;
    }
    std::printf("file      %s\nversion   %s\nname      %s\nfps       %g\nframes    %zu",
                path.c_str(), seq->version.c_str(), seq->name.c_str(), seq->fps,
                seq->frames.size());
    if (!seq->frames.empty()) std::printf(" (%.2f s)", seq->frames.size() / seq->fps);
    std::printf("\n\n%-4s %-24s %-6s %7s %9s %9s\n", "FAP", "name", "unit", "frames", "min", "max");
    for (int id = 1; id <= mpeg4::kFapCount; ++id) {
        long used = 0;
        long lo = std::numeric_limits<long>::max(), hi = std::numeric_limits<long>::min();
        for (const auto &f : seq->frames) {
            if (!f.mask.test(static_cast<std::size_t>(id - 1))) continue;
            ++used;
            const long v = id == 1   ? f.viseme[0]
                           : id == 2 ? f.expression[0]
                                     : f.values[static_cast<std::size_t>(id - 1)];
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
        if (!used) continue;
        const auto &info = mpeg4::fapInfo(id);
        std::printf("%-4d %-24.*s %-6.*s %7ld %9ld %9ld%s\n", id, static_cast<int>(info.name.size()),
                    info.name.data(), static_cast<int>(mpeg4::toString(info.unit).size()),
                    mpeg4::toString(info.unit).data(), used, lo, hi,
                    id <= 2 ? "  (first value)" : "");
    }
    return 0;
}

int main(int argc, char **argv) {
    // Whatever a library throws on an input nobody tried ends as a message and status 1.
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::cerr << "ftd-fap: unexpected failure: " << e.what() << "\n";
        return 1;
    }
}
