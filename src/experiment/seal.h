// Sealed artefacts: every file a run keeps for resuming carries its kind, the identity of the inputs it was
// computed from and a checksum, so that a truncated, corrupted or foreign file is detected, reported in one line
// (file and problem) and recomputed, never used (docs/robustness.md, "Artefacts, locks and resume").
//
// Three forms, one check:
//   - byte artefacts (descriptor parts, matches, PCA info): WriteSealedArtefact puts a seal header before the
//     payload; ReadSealedArtefact returns the payload only if the whole file checks out;
//   - files whose format other tools read (the fitted PCA's sklearn pickle, a built vocabulary's c_centers.pt):
//     SealFile writes a `<file>.seal` beside them after they are complete; UsableSealedFile checks both;
//   - result JSON files: WriteSealedResult appends a "seal" member (the checksum of the text before it), so the
//     file stays plain JSON; ReadSealedResult checks it and the run_id.
// Identities are strings; artefacts under a key folder use "<key folder>/<file name>" (ArtefactIdentity): the
// folder name is a key of everything the artefacts depend on (artefact version, image lists, cache, vocabulary
// and PCA file stamps, the configuration prefix), and key.txt in it spells that out.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "util/fs.h"

namespace vpr {

// One line on stderr (as a warning, but not recorded in results: it is about the work folder, not the result)
// naming the file and the problem; kept for TakeArtefactReports.
// `warning` false: an expected case (a result of another configuration), printed as information.
void ReportUnusableArtefact(const fs::path& file, const std::string& problem, bool warning = true);
std::vector<std::string> TakeArtefactReports();  // the reports since the last call (tests)

// 64-bit checksum (four multiply-xor lanes over 8-byte words): any single changed word changes it.
uint64_t Checksum64(std::string_view bytes);

// "<parent folder name>/<file name>" of `file`: the identity of an artefact kept in a key folder.
std::string ArtefactIdentity(const fs::path& file);

void WriteSealedArtefact(const fs::path& file, std::string_view kind, std::string_view identity,
                         std::string_view payload);
// The payload, or nullopt when the file is absent (silently) or unusable (one warning naming the file and the
// problem: truncated, corrupt, not sealed, another kind, other inputs).
std::optional<std::string> ReadSealedArtefact(const fs::path& file, std::string_view kind, std::string_view identity);
// What is wrong with the bytes of a sealed artefact ("" when nothing). With check_payload false only the header,
// kind, identity and length are checked (no checksum: cheap enough for existence checks of large files).
std::string SealProblem(std::string_view bytes, std::string_view kind, std::string_view identity,
                        uint64_t file_size, bool check_payload = true);
// The first `payload_bytes` of the payload after checking the seal's header, kind, identity and the file's length
// but not the checksum (cheap existence checks of large files); nullopt as ReadSealedArtefact.
std::optional<std::string> PeekSealedArtefact(const fs::path& file, std::string_view kind, std::string_view identity,
                                              size_t payload_bytes);

// `<file>.seal`: kind, identity, size and checksum of a complete `file` written by another writer.
void SealFile(const fs::path& file, std::string_view kind, std::string_view identity);
// Whether `file` and its seal are present and agree (absent: false silently; otherwise one warning).
bool UsableSealedFile(const fs::path& file, std::string_view kind, std::string_view identity);

// Result JSON with a trailing "seal" member; read back only when sealed, intact and of `run_id` (an empty run_id
// accepts any). Absent: nullopt silently; unusable: one warning.
void WriteSealedResult(const fs::path& file, const nlohmann::ordered_json& result);
std::optional<nlohmann::ordered_json> ReadSealedResult(const fs::path& file, const std::string& run_id);

}  // namespace vpr
