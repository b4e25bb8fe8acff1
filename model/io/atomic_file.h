#pragma once
// Outputs are written atomically: to a temporary file beside the destination, then renamed, so
// a reader never sees half a file and a failed run leaves the old file in place. Refuses to
// write over any of the given input paths.
#include <string>
#include <vector>

namespace avs::io {

// Throws IoError (model/io/input_error.h) when the file cannot be written or would overwrite
// one of `inputs`.
void WriteFileAtomically(const std::string& path, const std::string& contents,
                         const std::vector<std::string>& inputs = {});

// Before long work: throws IoError when an output path names one of the inputs.
void CheckOutputsAreNotInputs(const std::vector<std::string>& outputs,
                              const std::vector<std::string>& inputs);

// True when a and b name the same existing file (or the same path when neither exists).
bool SameFile(const std::string& a, const std::string& b);

}  // namespace avs::io
