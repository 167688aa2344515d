#pragma once
// Which reader an input goes to, by extension (case-insensitive), PLY also by magic.

#include <fv/stage/PlyReader.h>
#include <fv/stage/Stager.h>
#include <fv/stage/StlReader.h>

#include <filesystem>
#include <string>

namespace fv {

// "ply", "obj", "stl", "off", "gltf", "glb"; throws fv::Error for anything else.
std::string detectInputFormat(const std::filesystem::path& path);

// Reads one input into the stager, between beginInput() and endInput().
void stageInput(const std::filesystem::path& path, Stager& stager, const PlyReadOptions& plyOptions = {},
                const StlReadOptions& stlOptions = {});

}  // namespace fv
