#include "serve/access.h"

#include <cstdint>
#include <random>

#include <arpa/inet.h>

#include "core/error.h"

namespace dvrx::serve {

bool isLoopbackHost(const std::string& host) {
    if (host == "localhost")
        return true;
    in_addr v4{};
    if (inet_pton(AF_INET, host.c_str(), &v4) == 1)
        return (ntohl(v4.s_addr) >> 24) == 127;
    in6_addr v6{};
    if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) {
        static const uint8_t loopback[16] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
        static const uint8_t mappedPrefix[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff};
        bool isLoopback = true, isMapped = true;
        for (int i = 0; i < 16; ++i)
            isLoopback = isLoopback && v6.s6_addr[i] == loopback[i];
        for (int i = 0; i < 12; ++i)
            isMapped = isMapped && v6.s6_addr[i] == mappedPrefix[i];
        return isLoopback || (isMapped && v6.s6_addr[12] == 127);
    }
    return false;
}

bool tokenRequired(const std::string& host, const std::string& token) {
    return !token.empty() || !isLoopbackHost(host);
}

std::string generateToken() {
    std::random_device rd;
    static const char* hex = "0123456789abcdef";
    std::string out;
    for (int word = 0; word < 4; ++word) { // 4 × 32 bits
        const uint32_t v = uint32_t(rd());
        for (int shift = 28; shift >= 0; shift -= 4)
            out += hex[(v >> shift) & 0xf];
    }
    return out;
}

void validateToken(const std::string& token) {
    for (const char c : token) {
        const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
                        (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '~' || c == '-';
        if (!ok)
            throw InputError("", "--token", "",
                             "may hold only A-Z, a-z, 0-9 and . _ ~ - (it travels in a URL, a "
                             "header and a cookie)");
    }
    if (token.size() < 16)
        throw InputError("", "--token", "",
                         "must be at least 16 characters long (" + std::to_string(token.size()) +
                             " given); leave --token out to have one generated");
}

bool tokensEqual(std::string_view given, std::string_view expected) {
    // Every byte of `expected` is looked at whatever `given` holds; no branch on content.
    volatile unsigned diff = given.size() == expected.size() ? 0u : 1u;
    for (size_t i = 0; i < expected.size(); ++i) {
        const unsigned char g = i < given.size() ? static_cast<unsigned char>(given[i]) : 0;
        diff = diff | (g ^ static_cast<unsigned char>(expected[i]));
    }
    return diff == 0;
}

std::string startUrl(const std::string& host, int port, const std::string& token) {
    const std::string h = host.find(':') != std::string::npos ? "[" + host + "]" : host;
    std::string url = "http://" + h + ":" + std::to_string(port) + "/";
    if (!token.empty())
        url += "?token=" + token;
    return url;
}

std::string bearerToken(std::string_view authorization) {
    constexpr std::string_view scheme = "bearer ";
    if (authorization.size() <= scheme.size())
        return "";
    for (size_t i = 0; i < scheme.size(); ++i) {
        char c = authorization[i];
        if (c >= 'A' && c <= 'Z')
            c = char(c - 'A' + 'a');
        if (c != scheme[i])
            return "";
    }
    std::string_view t = authorization.substr(scheme.size());
    while (!t.empty() && t.front() == ' ')
        t.remove_prefix(1);
    while (!t.empty() && (t.back() == ' ' || t.back() == '\t'))
        t.remove_suffix(1);
    return std::string(t);
}

std::vector<std::string> tokenCookies(const std::vector<std::string>& cookieHeaders) {
    std::vector<std::string> out;
    for (const std::string& header : cookieHeaders) {
        size_t at = 0;
        while (at <= header.size()) {
            size_t end = header.find(';', at);
            if (end == std::string::npos)
                end = header.size();
            std::string_view pair(header.data() + at, end - at);
            while (!pair.empty() && (pair.front() == ' ' || pair.front() == '\t'))
                pair.remove_prefix(1);
            while (!pair.empty() && (pair.back() == ' ' || pair.back() == '\t'))
                pair.remove_suffix(1);
            const size_t eq = pair.find('=');
            if (eq != std::string_view::npos && pair.substr(0, eq) == kTokenCookie) {
                std::string_view value = pair.substr(eq + 1);
                if (value.size() >= 2 && value.front() == '"' && value.back() == '"')
                    value = value.substr(1, value.size() - 2);
                out.emplace_back(value);
            }
            at = end + 1;
        }
    }
    return out;
}

Access decideAccess(const std::string& token, const AccessRequest& req) {
    if (token.empty())
        return Access::Allowed;
    if (req.method == "GET" && req.path == "/" && req.hasQueryToken)
        return tokensEqual(req.queryToken, token) ? Access::StartUrl : Access::Denied;
    bool ok = false;
    // Every form is compared (no early exit), so the answer's timing says nothing about which.
    if (!req.authorization.empty())
        ok = tokensEqual(bearerToken(req.authorization), token) || ok;
    for (const std::string& c : tokenCookies(req.cookieHeaders))
        ok = tokensEqual(c, token) || ok;
    return ok ? Access::Allowed : Access::Denied;
}

std::string tokenCookieHeader(const std::string& token) {
    return std::string(kTokenCookie) + "=" + token + "; Path=/; HttpOnly; SameSite=Strict";
}

} // namespace dvrx::serve
