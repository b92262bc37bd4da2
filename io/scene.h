#pragma once
/// \file scene.h
/// Scenes (SPEC §9): a JSON file naming the volume, TF, camera, image size, threshold and the
/// default pair to compare. The schema is documented in scenes/README.md; unknown keys are
/// rejected with the key's name. Paths inside a scene are relative to the scene file.

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <variant>

#include <nlohmann/json.hpp>

#include "core/algorithm.h"
#include "core/camera.h"
#include "core/grid.h"
#include "core/transfer_function.h"
#include "core/volume.h"
#include "io/volume_io.h"

namespace dvrx {

struct CameraSpec {
    Projection projection = Projection::Orthographic;
    std::variant<OrbitView, ExplicitView> view = OrbitView{};
};

/// Command-line options that override the scene (SPEC §9 last bullet).
struct SceneOverrides {
    std::optional<int> width, height;
    std::optional<OrbitView> view;     ///< --view AZ,EL[,ROLL]: switches to the orbit form
    std::optional<double> threshold;   ///< --threshold T: the same as stop = {opacity, T}
    std::optional<StopCondition> stop; ///< --stop KIND:T (replaces the scene's stop/threshold)
    std::optional<double> step;        ///< --step H (world units, > 0)
    std::optional<Projection> projection;
    std::optional<double> nanAs;
    ResourceLimits limits;
    /// Keep only a box of the volume's vertices (one rank of a distributed render: a region
    /// grid, core/grid.h; io/volume_io.h's VolumeRegion). Null: the whole volume.
    const VolumeRegion* region = nullptr;
};

struct Scene {
    std::filesystem::path path; ///< the scene file ("" for a scene built in code)
    std::string name;           ///< file stem or the "name" key
    nlohmann::json json;        ///< the scene as written, after overrides (for reproduction)
    Grid grid;
    TransferFunction tf;
    CameraSpec camera;
    int width = 256, height = 256;
    std::string compareA = "proj-gouraud", compareB = "ray-face-data";
    /// The scene's "threshold" and "step" (SPEC §9), after the command line's overrides: the one
    /// place they live. Every run's RenderOptions start from these (threads, metrics and the
    /// other run settings are the front end's).
    RenderOptions render;

    /// The camera of §3 for this scene's grid and image size.
    Camera makeCamera() const;
    /// What the renderers read: the grid and the TF (a view into this scene).
    Volume volume() const { return {grid, tf}; }
};

/// Parse and validate a scene file and load its volume. Throws InputError naming the scene
/// file (or the volume file), the field and the value.
Scene loadScene(const std::filesystem::path& path, const SceneOverrides& overrides = {});

/// The same from JSON text already in memory; `path` is used for messages and relative paths.
Scene parseScene(const nlohmann::json& json, const std::filesystem::path& path,
                 const SceneOverrides& overrides = {});

/// How a scene's volume is read: given the scene's "volume" object (after overrides) and the
/// function that reads it as parseScene would, return the grid. A front end that loads the same
/// volume many times (the web workbench) keeps the grids it read and returns a copy.
using VolumeReader =
    std::function<Grid(const nlohmann::json& volume, const std::function<Grid()>& read)>;

/// parseScene with the volume read through `reader` (every other check is the same).
Scene parseScene(const nlohmann::json& json, const std::filesystem::path& path,
                 const SceneOverrides& overrides, const VolumeReader& reader);

/// A scene file's JSON, read with the limits and messages of loadScene (at most 16 MiB; missing,
/// folder, unreadable or malformed JSON: InputError naming the file). loadScene is
/// parseScene(readSceneJson(path), path, overrides).
nlohmann::json readSceneJson(const std::filesystem::path& path);

/// `dvrx judge --from-vtk vtk.json` (SPEC §11): the scene with the view, TF and image size of an
/// outside VTK run. `vtkJson` holds {"camera": {VTK camera keys}, "transfer_function": {VTK TF
/// keys}, "image": {"width", "height"}}, each part optional (scenes/README.md, "vtk_camera",
/// "vtk_transfer_function"); the result has "vtk_camera" / "vtk_transfer_function" in place of
/// "camera" / "transfer_function", and "image" set. Each part is checked here: errors name
/// vtk.json and its field ("camera.view_up"); parse the result with parseScene.
nlohmann::json applyVtkConventions(nlohmann::json scene, const std::filesystem::path& vtkJson);

/// Check a threshold (SPEC §10: must lie in (0, 1]); throws InputError with `field`.
void validateThreshold(double t, const std::string& file, const std::string& field);

/// Check a stopping condition: opacity T ∈ (0, 1] (validateThreshold), intensity T finite and
/// > 0 with no upper bound (emitted colours are not bounded by 1, SPEC §2; a T above what a ray
/// reaches leaves it unreached). Throws InputError with `field` and `text` (the value as given).
void validateStop(const StopCondition& stop, const std::string& file, const std::string& field,
                  const std::string& text);

/// "KIND:T" (`--stop`, e.g. "intensity:0.3"; KIND opacity or intensity), checked by
/// validateStop; throws InputError naming `field` and the text.
StopCondition parseStopText(const std::string& text, const std::string& field);

/// "AZ,EL[,ROLL]" in degrees (`--view`, a sweep's views): an orbit view with zoom 1, roll 0 when
/// left out. Throws InputError naming `field` and the text.
OrbitView parseViewText(const std::string& text, const std::string& field);

/// "WxH" (`--size`, a sweep's sizes), each from 1 to 999999999: {W, H}. Throws InputError naming
/// `field` and the text.
std::array<int, 2> parseSizeText(const std::string& text, const std::string& field);

/// The scene's JSON form {"kind": ..., "value": T}.
nlohmann::json stopJson(const StopCondition& stop);

} // namespace dvrx
