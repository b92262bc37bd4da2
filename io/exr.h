#pragma once
/// \file exr.h
/// A LayeredImage as one OpenEXR file (SPEC §7): float32 channels, ZIP compression, one string
/// attribute per entry of `attributes`; and the atomic write every output file goes through.

#include <filesystem>
#include <functional>

#include "core/layered_image.h"

namespace dvrx {

/// Write as a single-part scanline OpenEXR file, float32, ZIP compression. Written to a
/// temporary file in the same folder and renamed into place, so a failure leaves no partial
/// output. Throws InputError (field "-o") when the folder does not exist or is not writable.
void writeExr(const LayeredImage& image, const std::filesystem::path& path);

/// Read every channel (as float) and every string attribute of an EXR file. Throws InputError
/// naming the file when it is missing or not a valid EXR.
LayeredImage readExr(const std::filesystem::path& path);

/// Write an output file atomically: `write` is called with a temporary path in the same folder
/// as `path` (`<path>.tmp-<pid>`), which is then renamed onto `path`. If `write` throws, the
/// temporary file is removed and the exception propagates, so no partial output remains.
/// Throws InputError (field "-o", value `path`) when the folder does not exist or the rename
/// fails. Used by writeExr and the PNG writers; usable for any other output file.
void writeFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& tmp)>& write);

} // namespace dvrx
