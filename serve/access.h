#pragma once
/// \file access.h
/// Who may talk to `dvrx serve` (SPEC §8, docs/serve.md "Security"): on loopback without
/// `--token` anyone on this machine; otherwise only requests carrying the access token, as
/// `Authorization: Bearer T` or the `dvrx_token` cookie that the start URL `/?token=T` sets.
/// Kept apart from the HTTP library so that the decisions are tested as plain functions.

#include <string>
#include <string_view>
#include <vector>

namespace dvrx::serve {

/// The cookie the start URL sets (HttpOnly, SameSite=Strict, Path=/).
inline constexpr std::string_view kTokenCookie = "dvrx_token";

/// Whether `host` is a loopback address: "localhost", 127.0.0.0/8, ::1 or ::ffff:127.x.y.z.
/// Anything else (0.0.0.0, ::, a name, another address) is not.
bool isLoopbackHost(const std::string& host);

/// Whether every request must carry the token: a `--token` was given, or `host` is not loopback.
bool tokenRequired(const std::string& host, const std::string& token);

/// A fresh access token: 128 bits from std::random_device, as 32 lowercase hex digits.
std::string generateToken();

/// Throws InputError (field "--token") for a token that could not travel unescaped in a URL,
/// a header and a cookie ([A-Za-z0-9._~-]) or is shorter than 16 characters.
void validateToken(const std::string& token);

/// `given == expected` in time that does not depend on where they differ: every byte of
/// equal-length strings is compared; a length mismatch is false, and the loop over
/// `expected` still runs to its end.
bool tokensEqual(std::string_view given, std::string_view expected);

/// http://HOST:PORT/?token=T (IPv6 addresses in brackets); without the query when `token` is "".
std::string startUrl(const std::string& host, int port, const std::string& token);

/// The token of an `Authorization` header value ("Bearer T", the scheme in any case), or "".
std::string bearerToken(std::string_view authorization);

/// Every `dvrx_token` value of the request's Cookie headers.
std::vector<std::string> tokenCookies(const std::vector<std::string>& cookieHeaders);

/// What one request gets.
enum class Access {
    Allowed,  ///< on to the routes
    StartUrl, ///< GET / with the right ?token=: set the cookie, 303 to /
    Denied,   ///< 401, empty body, WWW-Authenticate: Bearer
};

/// The request as the access check sees it.
struct AccessRequest {
    std::string method, path; ///< path without the query
    bool hasQueryToken = false;
    std::string queryToken;                 ///< the `token` query parameter
    std::string authorization;              ///< the Authorization header, "" when absent
    std::vector<std::string> cookieHeaders; ///< every Cookie header
};

/// The decision for `req` when the server's token is `token` ("": no token needed, everything
/// is allowed). Only GET / takes the token in its query string; anywhere else it does not count.
Access decideAccess(const std::string& token, const AccessRequest& req);

/// The Set-Cookie value of the start URL's answer.
std::string tokenCookieHeader(const std::string& token);

} // namespace dvrx::serve
