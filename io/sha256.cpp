#include "io/sha256.h"

#include <algorithm>
#include <cstring>

namespace dvrx {

namespace {

/// FIPS 180-4 §4.2.2: the first 32 bits of the fractional parts of the cube roots of the first
/// 64 primes.
constexpr uint32_t kRound[64] = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

inline uint32_t rotr(uint32_t x, int n) {
    return (x >> n) | (x << (32 - n));
}

} // namespace

Sha256::Sha256() {
    // FIPS 180-4 §5.3.3: the initial hash value (square roots of the first 8 primes).
    static constexpr uint32_t kInit[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                          0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
    std::memcpy(m_h, kInit, sizeof(m_h));
    std::memset(m_buf, 0, sizeof(m_buf));
}

void Sha256::block(const uint8_t* p) {
    // Message schedule (§6.2.2 step 1); words are big-endian regardless of the host.
    uint32_t w[64];
    for (int t = 0; t < 16; ++t)
        w[t] = uint32_t(p[4 * t]) << 24 | uint32_t(p[4 * t + 1]) << 16 |
               uint32_t(p[4 * t + 2]) << 8 | uint32_t(p[4 * t + 3]);
    for (int t = 16; t < 64; ++t) {
        const uint32_t s0 = rotr(w[t - 15], 7) ^ rotr(w[t - 15], 18) ^ (w[t - 15] >> 3);
        const uint32_t s1 = rotr(w[t - 2], 17) ^ rotr(w[t - 2], 19) ^ (w[t - 2] >> 10);
        w[t] = w[t - 16] + s0 + w[t - 7] + s1;
    }
    // Compression (steps 2-4).
    uint32_t a = m_h[0], b = m_h[1], c = m_h[2], d = m_h[3];
    uint32_t e = m_h[4], f = m_h[5], g = m_h[6], h = m_h[7];
    for (int t = 0; t < 64; ++t) {
        const uint32_t bigS1 = rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25);
        const uint32_t ch = (e & f) ^ (~e & g);
        const uint32_t t1 = h + bigS1 + ch + kRound[t] + w[t];
        const uint32_t bigS0 = rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22);
        const uint32_t maj = (a & b) ^ (a & c) ^ (b & c);
        const uint32_t t2 = bigS0 + maj;
        h = g;
        g = f;
        f = e;
        e = d + t1;
        d = c;
        c = b;
        b = a;
        a = t1 + t2;
    }
    m_h[0] += a;
    m_h[1] += b;
    m_h[2] += c;
    m_h[3] += d;
    m_h[4] += e;
    m_h[5] += f;
    m_h[6] += g;
    m_h[7] += h;
}

void Sha256::update(const void* data, size_t bytes) {
    const auto* p = static_cast<const uint8_t*>(data);
    m_totalBytes += bytes;
    // Top up a partly filled block first, then hash whole blocks straight from the input.
    if (m_bufLen > 0) {
        const size_t take = std::min(bytes, sizeof(m_buf) - m_bufLen);
        std::memcpy(m_buf + m_bufLen, p, take);
        m_bufLen += take;
        p += take;
        bytes -= take;
        if (m_bufLen < sizeof(m_buf))
            return;
        block(m_buf);
        m_bufLen = 0;
    }
    for (; bytes >= 64; bytes -= 64, p += 64)
        block(p);
    if (bytes > 0) {
        std::memcpy(m_buf, p, bytes);
        m_bufLen = bytes;
    }
}

std::string Sha256::hexDigest() {
    // Padding (§5.1.1): a 1 bit, zeros up to 56 mod 64, then the length in bits, big-endian.
    const uint64_t bits = m_totalBytes * 8;
    m_buf[m_bufLen++] = 0x80;
    if (m_bufLen > 56) {
        std::memset(m_buf + m_bufLen, 0, 64 - m_bufLen);
        block(m_buf);
        m_bufLen = 0;
    }
    std::memset(m_buf + m_bufLen, 0, 56 - m_bufLen);
    for (int i = 0; i < 8; ++i)
        m_buf[56 + i] = uint8_t(bits >> (56 - 8 * i));
    block(m_buf);
    m_bufLen = 0;

    static constexpr char kHex[] = "0123456789abcdef";
    std::string out(64, '0');
    for (int i = 0; i < 8; ++i)
        for (int n = 0; n < 8; ++n)
            out[size_t(8 * i + n)] = kHex[(m_h[i] >> (28 - 4 * n)) & 0xf];
    // Leave the object ready for a new message rather than in a half-finished state.
    *this = Sha256();
    return out;
}

std::string sha256Hex(const void* data, size_t bytes) {
    Sha256 h;
    h.update(data, bytes);
    return h.hexDigest();
}

} // namespace dvrx
