#pragma once
/// \file error.h
/// The two error channels of dvrx (STYLE point 7):
///  - bad input throws dvrx::InputError naming the file, the field and the value; apps/ turns it
///    into one message and exit status 2;
///  - a broken internal invariant hits DVRX_CHECK*, which prints both sides and aborts.

#include <sstream>
#include <stdexcept>
#include <string>

namespace dvrx {

/// Bad input: a file, a field inside it (dotted path, e.g. "volume.dims[2]") and the offending
/// value. Any part may be empty when it does not apply (a command-line option has no file).
class InputError : public std::runtime_error {
public:
    InputError(std::string file, std::string field, std::string value, std::string reason)
        : std::runtime_error(reason), m_file(std::move(file)), m_field(std::move(field)),
          m_value(std::move(value)), m_reason(std::move(reason)) {}

    const std::string& file() const { return m_file; }
    const std::string& field() const { return m_field; }
    const std::string& value() const { return m_value; }
    const std::string& reason() const { return m_reason; }

    /// Fill in the file when a lower layer (a TF parser, a camera) did not know it.
    InputError withFile(const std::string& file) const {
        return InputError(m_file.empty() ? file : m_file, m_field, m_value, m_reason);
    }
    /// Prefix the field with an enclosing path ("transfer_function" + ".points[2]").
    InputError withFieldPrefix(const std::string& prefix) const {
        return InputError(m_file, m_field.empty() ? prefix : prefix + "." + m_field, m_value,
                          m_reason);
    }

    /// "file: field = value: reason" with empty parts left out.
    std::string message() const {
        std::ostringstream os;
        if (!m_file.empty())
            os << m_file << ": ";
        if (!m_field.empty()) {
            os << m_field;
            if (!m_value.empty())
                os << " = " << m_value;
            os << ": ";
        } else if (!m_value.empty()) {
            os << "'" << m_value << "': ";
        }
        os << m_reason;
        return os.str();
    }

private:
    std::string m_file, m_field, m_value, m_reason;
};

namespace detail {
[[noreturn]] void checkFailed(const char* file, int line, const std::string& what);
}

} // namespace dvrx

/// Internal invariant checks: always on (cheap ones); DVRX_DCHECK* only in debug builds.
#define DVRX_CHECK(cond)                                                                           \
    do {                                                                                           \
        if (!(cond))                                                                               \
            ::dvrx::detail::checkFailed(__FILE__, __LINE__, "CHECK(" #cond ") failed");            \
    } while (0)

#define DVRX_CHECK_OP(a, op, b)                                                                    \
    do {                                                                                           \
        const auto& dvrxA_ = (a);                                                                  \
        const auto& dvrxB_ = (b);                                                                  \
        if (!(dvrxA_ op dvrxB_)) {                                                                 \
            std::ostringstream dvrxOs_;                                                            \
            dvrxOs_ << "CHECK(" #a " " #op " " #b ") failed: " << dvrxA_ << " vs " << dvrxB_;      \
            ::dvrx::detail::checkFailed(__FILE__, __LINE__, dvrxOs_.str());                        \
        }                                                                                          \
    } while (0)
#define DVRX_CHECK_EQ(a, b) DVRX_CHECK_OP(a, ==, b)
#define DVRX_CHECK_LE(a, b) DVRX_CHECK_OP(a, <=, b)
#define DVRX_CHECK_LT(a, b) DVRX_CHECK_OP(a, <, b)
#define DVRX_CHECK_GE(a, b) DVRX_CHECK_OP(a, >=, b)

#ifdef NDEBUG
#define DVRX_DCHECK(cond) ((void)0)
#define DVRX_DCHECK_LE(a, b) ((void)0)
#else
#define DVRX_DCHECK(cond) DVRX_CHECK(cond)
#define DVRX_DCHECK_LE(a, b) DVRX_CHECK_LE(a, b)
#endif
