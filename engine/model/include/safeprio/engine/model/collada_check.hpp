// The sizes a COLLADA (.dae) file declares, checked against the data it holds
// before assimp reads it.
//
// assimp's COLLADA parser (5.2, also its current master) reserves memory from
// the counts a file declares before it reads the values that fill them, and it
// reads a <p> index list with a loop that stops only at the end of the text:
// a character that is neither a digit nor a separator (a stray '"') is never
// consumed, and the loop appends index 0 until memory runs out (4.8 GB
// requested for a 957-byte file; docs/RELIABILITY.md). This check bounds every
// such size by the data behind it, so what assimp allocates stays within a
// small multiple of the file's size:
//  - <p>, <h> and <vcount> of a primitive element, <vcount> and <v> of
//    <vertex_weights>: whitespace-separated non-negative decimal integers;
//  - <float_array>, <IDREF_array>, <Name_array>: `count` at most the values
//    the element holds;
//  - <triangles>, <lines>, <polylist> (`count`, the <input> `offset`s):
//    the indices they imply at most what each <p> holds (3 per triangle,
//    at least 1 per line — assimp tolerates wrong line counts — and the
//    <vcount> sum for polygons), and a <polylist>'s `count` at most its
//    <vcount> entries;
//  - <vertex_weights> `count` at most its <vcount> entries, their sum at most
//    the pairs of its <v>;
//  - <accessor> (`count`, `stride`, `offset`): its last element starts
//    inside the array it reads.
// What the check itself keeps grows with the nesting depth only (at most
// 1024 elements deep; assimp reads scene nodes recursively). It checks no
// more than that: the rest of the file is assimp's to judge.
#pragma once

#include <string>
#include <string_view>

namespace safeprio::engine {

/// True if assimp would read `head` (the file's first bytes) or a file named
/// `path` as COLLADA: a .dae or .zae name, or a <COLLADA root within the
/// first bytes.
bool looks_like_collada(const std::string& path, std::string_view head);

/// Throws std::invalid_argument "mesh file '<name>' line <n>: <element> ..."
/// at the first size that exceeds its data (see above).
void check_collada_sizes(std::string_view text, const std::string& name);

}  // namespace safeprio::engine
