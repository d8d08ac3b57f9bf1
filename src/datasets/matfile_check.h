// A structural check of MAT v5 files, run before matio opens one: matio allocates whatever sizes a file
// declares, so a damaged file of a few hundred bytes can make it ask for gigabytes or read past its buffers.
#pragma once

#include <string>
#include <string_view>

namespace vpr::mat {

// Walks every element of a v5 file (`bytes` = the whole file; compressed elements are inflated, at most
// 1 GiB each) and checks each declared size against the bytes that follow: element lengths, matrix
// dimensions (overflow), numeric and char data against numel x element size, the element counts of cells
// and structs, nesting depth (64). Tolerates the padding matio's compressed writer declares but does not
// write. Throws InputError naming `source`, the byte offset and what is wrong.
void CheckV5Structure(std::string_view bytes, const std::string& source);

}  // namespace vpr::mat
