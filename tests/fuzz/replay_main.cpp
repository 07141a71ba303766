// Replays saved inputs through a fuzz target without libFuzzer, so the normal g++ build (and the
// ASan+UBSan preset) runs every seed and every saved crash input as a regression test.
//   fuzz_TARGET FILE_OR_FOLDER...
// Runs LLVMFuzzerTestOneInput once per file (folders: every regular file in them, sorted, hidden
// files skipped). A crash fails the test by crashing; exit status 1 when an argument cannot be
// read or no input was found at all, so an emptied corpus folder does not pass silently.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size);

namespace {

bool readFile(const std::filesystem::path &path, std::string &bytes) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    return !in.bad();
}

}  // namespace

int main(int argc, char **argv) {
    namespace fs = std::filesystem;
    std::vector<fs::path> files;
    for (int i = 1; i < argc; ++i) {
        const fs::path arg(argv[i]);
        std::error_code ec;
        if (fs::is_directory(arg, ec)) {
            std::vector<fs::path> found;
            for (const auto &e : fs::directory_iterator(arg, ec)) {
                const std::string name = e.path().filename().string();
                if (e.is_regular_file() && !name.empty() && name[0] != '.') found.push_back(e.path());
            }
            std::sort(found.begin(), found.end());
            files.insert(files.end(), found.begin(), found.end());
        } else if (fs::is_regular_file(arg, ec)) {
            files.push_back(arg);
        } else {
            std::fprintf(stderr, "replay: %s: no such file or folder\n", argv[i]);
            return 1;
        }
    }
    if (files.empty()) {
        std::fprintf(stderr, "replay: no inputs\n");
        return 1;
    }
    std::string bytes;
    for (const fs::path &f : files) {
        if (!readFile(f, bytes)) {
            std::fprintf(stderr, "replay: %s: cannot read\n", f.c_str());
            return 1;
        }
        std::fprintf(stderr, "replay: %s (%zu bytes)\n", f.c_str(), bytes.size());
        // A copy of exactly `size` bytes, so ASan sees a read past the input as an overflow.
        const std::vector<std::uint8_t> copy(bytes.begin(), bytes.end());
        LLVMFuzzerTestOneInput(copy.empty() ? nullptr : copy.data(), copy.size());
    }
    std::printf("replay: %zu inputs ran\n", files.size());
    return 0;
}
