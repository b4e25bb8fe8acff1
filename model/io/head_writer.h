#pragma once
// Writing head files: an as-built head is the nominal head file's own text (comments kept) with
// its as_built block replaced by a new one, in the file's units. LoadHeadFile reads it back
// (model/io/head_file.h AsBuiltBlock; docs/identification.md describes the block).
#include <string>

#include "model/io/head_file.h"

namespace avs::io {

// The as_built block as YAML text (top-level key, two-space indent). Values and σ in the file's
// units; undetermined errors are written with `determined: false` and no σ; the covariance rows
// in internal units (rad, mm), model/head.h order; 17 significant digits throughout.
std::string FormatAsBuiltBlock(const Head& head, const FileUnits& units, const AsBuiltBlock& block);

// `original_text` with any top-level as_built block removed and FormatAsBuiltBlock appended.
std::string FormatAsBuiltHeadFile(const std::string& original_text, const Head& head,
                                  const FileUnits& units, const AsBuiltBlock& block);

// A whole head file for a head made by a program (e.g. `avs import urdf`): name, optional
// description, units, joints, links (file order = the head's, parents first), cameras (mount as a
// rotation matrix), every number in `units` in the shortest form that reads back exactly.
// `comment` (may be empty) is written first, each line prefixed with "# ".
std::string FormatHeadFile(const Head& head, const FileUnits& units, const std::string& description,
                           const std::string& comment);

}  // namespace avs::io
