#include "common/cli/cli.hpp"
#include "common/version/version.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace ftd::cli {

std::string formatDefault(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
}

Parser::Parser(std::string program, std::string synopsis, std::string description)
    : program_(std::move(program)), synopsis_(std::move(synopsis)),
      description_(std::move(description)) {
    flag("help", "show this help and exit (also -h)");
    flag("version", "print the version and exit");
}

void Parser::option(const std::string &name, const std::string &metavar, const std::string &help,
                    std::optional<std::string> defaultValue, bool repeatable) {
    order_.push_back(name);
    specs_[name] = Spec{metavar, help, std::move(defaultValue), true, repeatable};
}

void Parser::flag(const std::string &name, const std::string &help) {
    order_.push_back(name);
    specs_[name] = Spec{"", help, std::nullopt, false, false};
}

bool Parser::parse(int argc, char **argv, int &exitCode) {
    auto fail = [&](const std::string &why) {
        std::cerr << program_ << ": " << why << "\n(see " << program_ << " --help)\n";
        exitCode = 2;
        return false;
    };
    bool optionsEnded = false;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (optionsEnded) {
            positionals_.push_back(a);
            continue;
        }
        if (a == "--") {
            optionsEnded = true;
            continue;
        }
        if (a == "-h") a = "--help";
        if (a.rfind("--", 0) != 0) {
            if (a.size() > 1 && a[0] == '-') return fail("unknown option " + a);
            positionals_.push_back(a);
            continue;
        }
        std::string name = a.substr(2), value;
        bool inlineValue = false;
        if (const auto eq = name.find('='); eq != std::string::npos) {
            value = name.substr(eq + 1);
            name = name.substr(0, eq);
            inlineValue = true;
        }
        const auto it = specs_.find(name);
        if (it == specs_.end()) return fail("unknown option --" + name);
        if (!it->second.takesValue) {
            if (inlineValue) return fail("--" + name + " takes no value");
            values_[name].push_back("1");
            continue;
        }
        if (!inlineValue) {
            if (i + 1 >= argc) return fail("--" + name + " needs a value (" + it->second.metavar + ")");
            value = argv[++i];
        }
        auto &vals = values_[name];
        if (!vals.empty() && !it->second.repeatable) return fail("--" + name + " given twice");
        vals.push_back(value);
    }
    if (isSet("help")) {
        std::cout << help();
        exitCode = 0;
        return false;
    }
    if (isSet("version")) {
        std::cout << program_ << " " << ftd::version() << "\n";
        exitCode = 0;
        return false;
    }
    return true;
}

bool Parser::has(const std::string &name) const {
    if (values_.count(name)) return true;
    const auto it = specs_.find(name);
    return it != specs_.end() && it->second.def.has_value();
}

std::string Parser::get(const std::string &name) const {
    if (const auto it = values_.find(name); it != values_.end()) return it->second.back();
    const auto it = specs_.find(name);
    if (it == specs_.end() || !it->second.def) throw std::logic_error("option --" + name + " unset");
    return *it->second.def;
}

std::vector<std::string> Parser::all(const std::string &name) const {
    if (const auto it = values_.find(name); it != values_.end()) return it->second;
    return {};
}

bool Parser::isSet(const std::string &flag) const { return values_.count(flag) > 0; }

double Parser::getDouble(const std::string &name, double min, double max) const {
    const std::string s = get(name);
    char *end = nullptr;
    errno = 0;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0' || errno != 0 || !std::isfinite(v) || v < min || v > max) {
        std::ostringstream os;
        os << "--" << name << ": expected a number in [" << min << ", " << max << "], got '" << s
           << "'";
        throw std::runtime_error(os.str());
    }
    return v;
}

long Parser::getInt(const std::string &name, long min, long max) const {
    const std::string s = get(name);
    char *end = nullptr;
    errno = 0;
    const long v = std::strtol(s.c_str(), &end, 10);
    if (s.empty() || *end != '\0' || errno != 0 || v < min || v > max) {
        std::ostringstream os;
        os << "--" << name << ": expected an integer in [" << min << ", " << max << "], got '" << s
           << "'";
        throw std::runtime_error(os.str());
    }
    return v;
}

std::string Parser::help() const {
    std::ostringstream os;
    os << "usage: " << program_ << " " << synopsis_ << "\n\n" << description_ << "\n\noptions:\n";
    for (const auto &name : order_) {
        const Spec &s = specs_.at(name);
        std::string left = "  --" + name + (s.takesValue ? " " + s.metavar : "");
        os << left;
        if (left.size() < 28) os << std::string(28 - left.size(), ' ');
        else os << "\n" << std::string(28, ' ');
        // A help text's own line breaks continue in the help column.
        for (char c : s.help) {
            os << c;
            if (c == '\n') os << std::string(28, ' ');
        }
        if (s.def) os << " (default: " << *s.def << ")";
        if (s.repeatable) os << " (repeatable)";
        os << "\n";
    }
    return os.str();
}

Progress::Progress(std::string label, long total)
    : label_(std::move(label)), total_(total > 0 ? total : 1), tty_(::isatty(2) == 1) {}

void Progress::update(long done) {
    if (!tty_) return;
    const int permille = static_cast<int>(1000 * done / total_);
    if (permille == lastPermille_) return;
    lastPermille_ = permille;
    const int width = 30, filled = permille * width / 1000;
    std::fprintf(stderr, "\r%-18s [%s%s] %5.1f%% (%ld/%ld)", label_.c_str(),
                 std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - filled), '.').c_str(),
                 permille / 10.0, done, total_);
    std::fflush(stderr);
}

void Progress::finish() {
    if (tty_ && lastPermille_ >= 0) std::fprintf(stderr, "\n");
    lastPermille_ = -1;
}

}  // namespace ftd::cli
