// Private to src/volume: volumes read in a child process and handed to the parent in shared memory. The
// child reads the .vdb with OpenVDB and builds each flat tree directly in a memfd; the parent maps the
// trees read-only and never parses the file itself (docs/architecture.md, "Loading").
#pragma once
#include "brume/volume/volume.h"

#include <string>
#include <vector>

namespace brume {

// What the child reads: the density grid (loadVolume's choice), a vec3 grid's three components, or its
// six signed parts (loadVectorComponents).
enum class HandoffKind { Density, Components, SignedComponents };

// The parent's side: runs `exe __load-vdb ...` under runIsolated's limits and maps what it wrote.
std::vector<Volume> loadInChildProcess(const std::string& exe, HandoffKind kind, const std::string& path,
                                       const std::string& gridName, const InputOptions& options);

// The child's side (`__load-vdb FD KIND PATH GRID VOXEL_SIZE POINT_RADIUS POINT_DENSITY WARN`): reads and
// writes into FD; prints the error and returns 1, or returns 0.
int loadFileMain(const std::vector<std::string>& args);

// The loaders' in-process work, with the tree built where `allocate` says.
Volume loadVolumeHere(const std::string& path, const std::string& gridName, const InputOptions& options,
                      const TreeBuilder::Allocate& allocate);
std::vector<Volume> loadComponentsHere(const std::string& path, const std::string& gridName,
                                       const TreeBuilder::Allocate& allocate, bool signedParts = false);

} // namespace brume
