// Helpers of the fuzz harnesses: files in the process's scratch folder, property checks.
#pragma once

#include <cstddef>
#include <string>

namespace mdevio::fuzz {

// ScratchDir() + "/" + name.
std::string ScratchPath(const std::string& name);
// Writes exactly `size` bytes (replacing the file); throws std::runtime_error if it cannot.
void WriteBytes(const std::string& path, const void* data, size_t size);
// Throws FuzzPropertyViolation(what) unless property holds.
void Require(bool property, const std::string& what);

}  // namespace mdevio::fuzz
