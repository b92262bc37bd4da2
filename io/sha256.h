#pragma once
/// \file sha256.h
/// SHA-256 (FIPS 180-4) of a byte buffer, as lowercase hex: the volume checksum recorded in EXR
/// headers and checked against the sidecars in ../shared/data.

#include <cstddef>
#include <cstdint>
#include <string>

namespace dvrx {

class Sha256 {
public:
    Sha256();
    void update(const void* data, size_t bytes);
    std::string hexDigest(); ///< finishes the hash
private:
    void block(const uint8_t* p);
    uint32_t m_h[8];
    uint8_t m_buf[64];
    size_t m_bufLen = 0;
    uint64_t m_totalBytes = 0;
};

std::string sha256Hex(const void* data, size_t bytes);

} // namespace dvrx
