// `dvrx list`: algorithms (all nine of SPEC §4, built or not), generators, metrics, formats.

#include <iostream>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "core/metrics.h"
#include "core/transfer_function.h"
#include "io/colormap.h"
#include "io/generators.h"
#include "io/volume_io.h"

namespace dvrx::app {

Command addListCommand(CLI::App& app, const GlobalOptions&) {
    auto* cmd = app.add_subcommand("list", "List algorithms, generators, metrics and formats");
    auto json = std::make_shared<bool>(false);
    cmd->add_flag("--json", *json, "Machine-readable output");
    return [json]() {
        nlohmann::json j;
        for (const auto& a : registry().all())
            j["algorithms"].push_back(
                {{"name", a.name},
                 {"traversal", basisName(a.basis)},
                 {"basis", basisName(a.basis)},
                 {"segment_model", interpolationName(a.interpolation)},
                 {"sampling", samplingName(a.sampling)},
                 {"reciprocal",
                  a.reciprocal.empty() ? nlohmann::json() : nlohmann::json(a.reciprocal)},
                 {"takes_step", a.takesStep},
                 {"built", a.built()},
                 {"description", a.description}});
        for (const auto& gen : generatorList())
            j["generators"].push_back(
                {{"name", gen.name},
                 {"description", gen.description},
                 {"default_dims", {gen.defaultDims.x, gen.defaultDims.y, gen.defaultDims.z}},
                 {"params", gen.params}});
        for (Metric m : kAllMetrics)
            j["metrics"].push_back(
                {{"name", metricName(m)}, {"description", metricDescription(m)}});
        for (const auto& [ext, desc] : volumeFormats())
            j["formats"].push_back({{"extensions", ext}, {"description", desc}});
        for (auto k : {ColorMapKind::Rainbow, ColorMapKind::Grey, ColorMapKind::Viridis,
                       ColorMapKind::Diverging})
            j["colormaps"].push_back(colorMapName(k));
        j["tf_presets"] = TransferFunction::presetNames();
        if (*json) {
            std::cout << j.dump(2) << "\n";
            return 0;
        }
        std::cout << "Algorithms (--algo, SPEC §4):\n";
        for (const auto& a : j["algorithms"])
            std::printf("  %-18s %-16s %s%s\n", a["name"].get<std::string>().c_str(),
                        a["traversal"].get<std::string>().c_str(),
                        a["built"].get<bool>() ? "" : "[not built yet] ",
                        a["description"].get<std::string>().c_str());
        std::cout << "\nGenerators (volume.generator):\n";
        for (const auto& gen : generatorList())
            std::printf("  %-16s %dx%dx%d  %s  params: %s\n", gen.name.c_str(), gen.defaultDims.x,
                        gen.defaultDims.y, gen.defaultDims.z, gen.description.c_str(),
                        gen.params.c_str());
        std::cout << "\nMetrics (--metrics, EXR channels):\n";
        for (Metric m : kAllMetrics)
            std::printf("  %-10s %s\n", std::string(metricName(m)).c_str(),
                        std::string(metricDescription(m)).c_str());
        std::cout << "\nVolume formats (volume.file):\n";
        for (const auto& [ext, desc] : volumeFormats())
            std::printf("  %-18s %s\n", ext.c_str(), desc.c_str());
        std::cout << "\nColour maps: rainbow grey viridis diverging\n";
        std::cout << "Transfer function presets:";
        for (const auto& p : TransferFunction::presetNames())
            std::cout << " " << p;
        std::cout << "\n";
        return 0;
    };
}

} // namespace dvrx::app
