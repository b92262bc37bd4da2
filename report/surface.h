#pragma once
/// \file surface.h
/// The paper's surface visualization (SPEC §7): a height-field mesh over the image of the
/// per-pixel depth where the condition was reached ("sculpted" view), coloured by a metric
/// through a colour map, as VRML97 (.wrl, as in the paper) and glTF 2.0 binary (.glb).

#include <filesystem>
#include <string>

#include "core/layered_image.h"
#include "io/colormap.h"

namespace dvrx::report {

struct SurfaceOptions {
    std::string depthChannel = "metrics.pdepth"; ///< height of each pixel's vertex (world units)
    std::string colorChannel = "metrics.ncells"; ///< metric mapped to vertex colours
    ColorMapKind map = ColorMapKind::Rainbow;
    /// Pixels where this channel is 0 (e.g. "metrics.reached" or "a.A") are left out of the mesh;
    /// "" keeps every pixel.
    std::string maskChannel = "metrics.reached";
    /// World size of one pixel in the mesh plane, so that the relief has the true proportions
    /// of the scene. 0 (default): from the image's dvrx:camera attribute — the orthographic
    /// view width over the image width, or for perspective the pixel size at the distance of
    /// the view centre — else 1.
    double pixelSize = 0.0;
};

/// The pixel size options.pixelSize resolves to for these layers (see SurfaceOptions).
double sculptedPixelSize(const LayeredImage& layers, const SurfaceOptions& options);

/// Write the sculpted surface as VRML97 (IndexedFaceSet with per-vertex colours).
void writeSculptedVrml(const LayeredImage& layers, const SurfaceOptions& options,
                       const std::filesystem::path& path);

/// Write the same surface as glTF 2.0 binary (positions, normals, COLOR_0, indices).
void writeSculptedGlb(const LayeredImage& layers, const SurfaceOptions& options,
                      const std::filesystem::path& path);

/// How writeSculptedPreviewPng looks at the surface.
struct SurfacePreviewOptions {
    int width = 560, height = 420; ///< PNG size in pixels
    /// The viewer starts in front (on +Z, seeing the image as the camera did), turns by
    /// `azimuthDeg` about the image's vertical axis and rises by `elevationDeg` above it.
    double azimuthDeg = -30.0, elevationDeg = 35.0;
    /// The depth range drawn as this fraction of the image plane's larger side: the preview is
    /// schematic, not to scale (the .wrl and .glb are).
    double relief = 0.35;
};

/// A picture of the same surface, as the paper's VRML viewer showed it: the mesh seen from an
/// oblique direction, vertex colours with two-sided Lambert shading, over a dark background.
/// Written atomically as PNG.
void writeSculptedPreviewPng(const LayeredImage& layers, const SurfaceOptions& options,
                             const SurfacePreviewOptions& view, const std::filesystem::path& path);

} // namespace dvrx::report
