#pragma once
// A small command-line parser shared by the tools and the firmware: declared options, generated
// --help, and one-line errors naming the option at fault. Every program gets the same
// conventions from it: --help and -h print the help, --version prints "PROGRAM VERSION" (the
// ftd::version(), common/version/version.hpp), and "--" ends the options (what
// follows is positional even when it starts with "-"). Not thread-safe (used from main only).

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ftd::cli {

// `value` as an option's default is written in --help: the shortest form that reads back the
// same ("%g": 60, 0.5, 1e-05).
std::string formatDefault(double value);

class Parser {
public:
    Parser(std::string program, std::string synopsis, std::string description);

    // An option with a value (--name VALUE or --name=VALUE); repeatable ones collect every value.
    // `help` may hold line breaks: --help indents the lines after them under the first.
    void option(const std::string &name, const std::string &metavar, const std::string &help,
                std::optional<std::string> defaultValue = std::nullopt, bool repeatable = false);
    void flag(const std::string &name, const std::string &help);  // --name, no value

    // Parses argv. On --help/-h prints the help, on --version "PROGRAM VERSION", to stdout and
    // returns false with exitCode 0; on an error prints "PROGRAM: reason" and a hint to stderr
    // and returns false with exitCode 2.
    bool parse(int argc, char **argv, int &exitCode);

    bool has(const std::string &name) const;            // given, or has a default
    std::string get(const std::string &name) const;      // requires has(name)
    std::vector<std::string> all(const std::string &name) const;
    bool isSet(const std::string &flag) const;
    const std::vector<std::string> &positionals() const { return positionals_; }

    // Typed reads that throw std::runtime_error("--name: expected ..., got 'x'") on bad text.
    double getDouble(const std::string &name, double min, double max) const;
    long getInt(const std::string &name, long min, long max) const;

    std::string help() const;

private:
    struct Spec {
        std::string metavar, help;
        std::optional<std::string> def;
        bool takesValue = true, repeatable = false;
    };
    std::string program_, synopsis_, description_;
    std::vector<std::string> order_;
    std::map<std::string, Spec> specs_;
    std::map<std::string, std::vector<std::string>> values_;
    std::vector<std::string> positionals_;
};

// A progress bar on a terminal (stderr), silent elsewhere so logs stay clean.
class Progress {
public:
    Progress(std::string label, long total);
    void update(long done);
    void finish();

private:
    std::string label_;
    long total_;
    bool tty_;
    int lastPermille_ = -1;
};

}  // namespace ftd::cli
