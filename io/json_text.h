#pragma once
/// \file json_text.h
/// How values appear in input-error messages of the scene and generator parsers: numbers with
/// every digit, JSON values cut short so that one message stays one line.

#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

namespace dvrx::text {

/// A double with 17 significant digits (round-trips).
inline std::string num(double v) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
}

/// A JSON value as it appears in a message, cut to 60 characters.
inline std::string shortDump(const nlohmann::json& v) {
    std::string s = v.dump();
    if (s.size() > 60)
        s = s.substr(0, 57) + "...";
    return s;
}

} // namespace dvrx::text
