// One pair of functions per capture format; ImportCapture dispatches to them.
#pragma once

#include <filesystem>

#include "scenelabel/importers/importer.h"

namespace scenelabel {

bool LooksLikeStray(const std::filesystem::path& capture);
bool LooksLikeTum(const std::filesystem::path& capture);
bool LooksLikeSevenScenes(const std::filesystem::path& capture);
bool LooksLikeRedwood(const std::filesystem::path& capture);
bool LooksLikeSunRgbd(const std::filesystem::path& capture);

// Each writes the scene to `target` (staged, renamed into place) and returns what it wrote.
ImportResult ImportStray(const std::filesystem::path& capture, const std::filesystem::path& target,
                         const ImportOptions& options);
ImportResult ImportTum(const std::filesystem::path& capture, const std::filesystem::path& target,
                       const ImportOptions& options);
ImportResult ImportSevenScenes(const std::filesystem::path& capture,
                               const std::filesystem::path& target, const ImportOptions& options);
ImportResult ImportRedwood(const std::filesystem::path& capture,
                           const std::filesystem::path& target, const ImportOptions& options);
ImportResult ImportSunRgbd(const std::filesystem::path& capture,
                           const std::filesystem::path& target, const ImportOptions& options);

}  // namespace scenelabel
