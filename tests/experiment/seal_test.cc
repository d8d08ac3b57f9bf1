// The seal layer on its own: a sealed artefact, a sealed side file and a sealed result are read back only when
// intact, and each attack (truncation, a flipped byte, a foreign file) gets one report naming the file and the
// problem.
#include "experiment/seal.h"

#include <gtest/gtest.h>

#include "test_support.h"
#include "util/error.h"
#include "util/strings.h"

namespace vpr {
namespace {

void Truncate(const fs::path& f, size_t keep) {
  std::string b = ReadFile(f);
  b.resize(keep);
  WriteFileAtomic(f, b);
}

void FlipByte(const fs::path& f, size_t at) {
  std::string b = ReadFile(f);
  b[at] = static_cast<char>(b[at] ^ 0x20);
  WriteFileAtomic(f, b);
}

// The one report since the last call, which must name `file` and `problem`.
void ExpectOneReport(const fs::path& file, const std::string& problem) {
  const std::vector<std::string> r = TakeArtefactReports();
  ASSERT_EQ(r.size(), 1u) << (r.empty() ? "no report" : Join(r, "\n"));
  EXPECT_NE(r[0].find(fmt::format("'{}'", file.string())), std::string::npos) << r[0];
  EXPECT_NE(r[0].find(problem), std::string::npos) << r[0];
}

TEST(Checksum64, EverySingleByteChangeChangesIt) {
  std::string s(77, 'a');  // a tail that is not a whole word, and a whole 32-byte block
  for (size_t i = 0; i < s.size(); ++i) s[i] = static_cast<char>('a' + i % 26);
  const uint64_t base = Checksum64(s);
  for (size_t i = 0; i < s.size(); ++i)
    for (int bit = 0; bit < 8; ++bit) {
      std::string t = s;
      t[i] = static_cast<char>(t[i] ^ (1 << bit));
      EXPECT_NE(Checksum64(t), base) << "byte " << i << " bit " << bit;
    }
  EXPECT_NE(Checksum64(s.substr(0, 76)), base);
  EXPECT_NE(Checksum64(s + '\0'), base);  // the length counts
}

TEST(SealedArtefact, RoundTripAndEveryAttackIsReported) {
  const fs::path dir = test::TempDir() / "key0";
  const fs::path f = dir / "part.bin";
  const std::string payload(1000, 'x');
  WriteSealedArtefact(f, "descriptor-part", ArtefactIdentity(f), payload);
  EXPECT_EQ(ArtefactIdentity(f), "key0/part.bin");
  TakeArtefactReports();
  ASSERT_EQ(ReadSealedArtefact(f, "descriptor-part", ArtefactIdentity(f)).value_or(""), payload);
  EXPECT_TRUE(TakeArtefactReports().empty());
  EXPECT_FALSE(ReadSealedArtefact(dir / "absent.bin", "descriptor-part", "x"));  // absent: silent
  EXPECT_TRUE(TakeArtefactReports().empty());

  EXPECT_FALSE(ReadSealedArtefact(f, "matches", ArtefactIdentity(f)));
  ExpectOneReport(f, "foreign (a 'descriptor-part' artefact where a 'matches' was expected)");
  EXPECT_FALSE(ReadSealedArtefact(f, "descriptor-part", "key1/part.bin"));
  ExpectOneReport(f, "foreign (computed from other inputs: 'key0/part.bin', expected 'key1/part.bin')");

  const size_t size = ReadFile(f).size();
  FlipByte(f, size - 10);  // in the payload
  EXPECT_FALSE(ReadSealedArtefact(f, "descriptor-part", ArtefactIdentity(f)));
  ExpectOneReport(f, "corrupt (checksum mismatch)");
  // The cheap check sees the right length and header, so it does not notice a flipped payload byte.
  EXPECT_TRUE(PeekSealedArtefact(f, "descriptor-part", ArtefactIdentity(f), 4));

  WriteSealedArtefact(f, "descriptor-part", ArtefactIdentity(f), payload);
  Truncate(f, size - 1);
  EXPECT_FALSE(ReadSealedArtefact(f, "descriptor-part", ArtefactIdentity(f)));
  ExpectOneReport(f, "truncated or extended");
  EXPECT_FALSE(PeekSealedArtefact(f, "descriptor-part", ArtefactIdentity(f), 4));
  ExpectOneReport(f, "truncated or extended");
  Truncate(f, 5);
  EXPECT_FALSE(ReadSealedArtefact(f, "descriptor-part", ArtefactIdentity(f)));
  ExpectOneReport(f, "truncated (5 bytes");

  WriteFileAtomic(f, std::string(200, 'y'));  // an old-format or foreign file without a seal
  EXPECT_FALSE(ReadSealedArtefact(f, "descriptor-part", ArtefactIdentity(f)));
  ExpectOneReport(f, "no seal");
}

TEST(SealedFile, SideSealDetectsTruncationCorruptionAndForeignFiles) {
  const fs::path root = test::TempDir();
  const fs::path f = root / "pca-a" / "pca.pkl", other = root / "pca-b" / "pca.pkl";
  WriteFileAtomic(f, std::string(300, 'p'));
  WriteFileAtomic(other, std::string(300, 'q'));
  TakeArtefactReports();
  EXPECT_FALSE(UsableSealedFile(f, "pca-fit", ArtefactIdentity(f)));  // written, not yet sealed
  ExpectOneReport(f, "without its seal");
  SealFile(f, "pca-fit", ArtefactIdentity(f));
  SealFile(other, "pca-fit", ArtefactIdentity(other));
  EXPECT_TRUE(UsableSealedFile(f, "pca-fit", ArtefactIdentity(f)));
  EXPECT_TRUE(TakeArtefactReports().empty());

  FlipByte(f, 100);
  EXPECT_FALSE(UsableSealedFile(f, "pca-fit", ArtefactIdentity(f)));
  ExpectOneReport(f, "truncated or corrupt");
  Truncate(f, 299);
  EXPECT_FALSE(UsableSealedFile(f, "pca-fit", ArtefactIdentity(f)));
  ExpectOneReport(f, "truncated or corrupt");
  // A foreign pair (file and seal from another folder).
  fs::copy_file(other, f, fs::copy_options::overwrite_existing);
  fs::copy_file(other.string() + ".seal", f.string() + ".seal", fs::copy_options::overwrite_existing);
  EXPECT_FALSE(UsableSealedFile(f, "pca-fit", ArtefactIdentity(f)));
  ExpectOneReport(f.string() + ".seal", "foreign (computed from other inputs: 'pca-b/pca.pkl'");
}

TEST(SealedResult, StaysJsonAndIsReadOnlyWhenIntactAndCurrent) {
  const fs::path f = test::TempDir() / "cell.json";
  nlohmann::ordered_json j = {{"label", "a"}, {"run_id", "r1"}, {"recall", {{"1", 0.5}}}};
  WriteSealedResult(f, j);
  const auto plain = nlohmann::ordered_json::parse(ReadFile(f));  // still plain JSON, the seal last
  EXPECT_EQ(plain.back().get<std::string>().substr(0, 18), "vprbench-result-v1");
  TakeArtefactReports();
  const auto back = ReadSealedResult(f, "r1");
  ASSERT_TRUE(back);
  EXPECT_EQ((*back)["recall"]["1"], 0.5);
  EXPECT_TRUE(TakeArtefactReports().empty());
  WriteSealedResult(f, *back);  // re-sealing a read result replaces its seal
  EXPECT_TRUE(ReadSealedResult(f, "r1"));

  EXPECT_FALSE(ReadSealedResult(f, "r2"));
  ExpectOneReport(f, "a result of another configuration or other data (run_id r1, now r2)");
  std::string text = ReadFile(f);
  const size_t at = text.find("0.5");
  text[at + 2] = '7';  // 0.7: still valid JSON, but not what was written
  WriteFileAtomic(f, text);
  EXPECT_FALSE(ReadSealedResult(f, "r1"));
  ExpectOneReport(f, "corrupt (checksum mismatch)");
  WriteSealedResult(f, j);
  Truncate(f, ReadFile(f).size() / 2);
  EXPECT_FALSE(ReadSealedResult(f, "r1"));
  ExpectOneReport(f, "not sealed");
  WriteFileAtomic(f, j.dump(1));  // a result written without a seal
  EXPECT_FALSE(ReadSealedResult(f, "r1"));
  ExpectOneReport(f, "not sealed");
}

TEST(ParseMemorySize, UnitsArePowersOf1024) {
  EXPECT_EQ(ParseMemorySize("4096", "--max-memory"), 4096);
  EXPECT_EQ(ParseMemorySize("8G", "--max-memory"), 8ll << 30);
  EXPECT_EQ(ParseMemorySize("512m", "--max-memory"), 512ll << 20);
  EXPECT_EQ(ParseMemorySize("1.5GiB", "--max-memory"), 3ll << 29);
  EXPECT_EQ(ParseMemorySize("2 TB", "--max-memory"), 2ll << 40);
  EXPECT_THROW_WITH(ParseMemorySize("8X", "--max-memory"), "--max-memory '8X'", "8G");
  EXPECT_THROW_WITH(ParseMemorySize("G", "--max-memory"), "--max-memory 'G'");
  EXPECT_THROW_WITH(ParseMemorySize("0", "--max-memory"), "at least 1 byte");
}

}  // namespace
}  // namespace vpr
