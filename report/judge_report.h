#pragma once
/// \file judge_report.h
/// The page of `dvrx judge --report DIR` (docs/judge.md): per judged image the verdict, the
/// errors before any fit, the fitted conventions with the residual after each, the reference,
/// the test, the error and residual maps, the residual binned by the reference's data-level
/// layers (tables and bar charts), and the worst pixels with a ready `dvrx probe` line. One
/// self-contained HTML page (pictures inlined), its PNGs and judge.json beside it.

#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "crossval/judge.h"

namespace dvrx::report {

/// Writes DIR/index.html, DIR/judge.json and the pictures; returns every file (index.html last).
std::vector<std::filesystem::path>
writeJudgeReport(const std::filesystem::path& dir,
                 const std::vector<crossval::JudgeResult>& results, const nlohmann::json& scene);

} // namespace dvrx::report
