// Error types: thrown where input is read, caught once in main and mapped to an exit status.
#pragma once
#include <stdexcept>
#include <string>

namespace brume {

// Base of every error brume reports to a user. The message is one line naming the file or option.
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// A bad command line: exit status 2.
class UsageError : public Error {
public:
    using Error::Error;
};

// A file that cannot be read or written, or whose content is wrong: exit status 1.
class IoError : public Error {
public:
    using Error::Error;
};

// A value out of range in a scene or on the command line that is only found after parsing.
class ValueError : public Error {
public:
    using Error::Error;
};

// An internal invariant that failed; always on, and prints the values involved.
[[noreturn]] void checkFailed(const char* expr, const char* file, int line, const std::string& values);

} // namespace brume

#define BRUME_CHECK(cond, values)                                                  \
    do {                                                                           \
        if (!(cond)) ::brume::checkFailed(#cond, __FILE__, __LINE__, (values));   \
    } while (0)

// BRUME_CHECK_EQ(a, b): like pbrt's CHECK_EQ, always on, printing both values when they differ.
#define BRUME_CHECK_EQ(a, b)                                                                                    \
    do {                                                                                                        \
        const auto& brumeA_ = (a);                                                                              \
        const auto& brumeB_ = (b);                                                                              \
        if (!(brumeA_ == brumeB_))                                                                              \
            ::brume::checkFailed(#a " == " #b, __FILE__, __LINE__,                                             \
                                 std::string(#a " = ") + std::to_string(brumeA_) + ", " #b " = " + std::to_string(brumeB_)); \
    } while (0)
