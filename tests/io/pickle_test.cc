// Restricted unpickler: individual opcodes from hand-made byte strings, refused globals, malformed input, the
// Python-made fixtures of tests/data/io (see its README), and writer round trips.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "io/pickle.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr::py {
namespace {

// A byte string from a literal, embedded NULs included.
template <size_t N>
std::string B(const char (&s)[N]) {
  return std::string(s, N - 1);
}

ValuePtr U(std::string_view bytes, const std::string& source = "test.pkl") {
  UnpickleOptions opt;
  opt.source = source;
  return Unpickle(bytes, opt);
}

fs::path Data(const std::string& name) { return test::DataDir() / "io" / name; }

TEST(Unpickle, Integers) {
  EXPECT_EQ(U(B("\x80\x02K\x05."))->i, 5);
  EXPECT_EQ(U(B("\x80\x02M\x34\x12."))->i, 0x1234);
  EXPECT_EQ(U(B("\x80\x02J\xff\xff\xff\xff."))->i, -1);
  EXPECT_EQ(U(B("I42\n."))->i, 42);
  EXPECT_EQ(U(B("I-42\n."))->i, -42);
  EXPECT_EQ(U(B("I01\n."))->kind, Kind::kBool);
  EXPECT_TRUE(U(B("I01\n."))->b);
  EXPECT_EQ(U(B("L123456789012L\n."))->i, 123456789012);
  // LONG1: little-endian two's complement of any length.
  EXPECT_EQ(U(std::string("\x80\x02\x8a\x00.", 5))->i, 0);
  EXPECT_EQ(U(B("\x80\x02\x8a\x01\xff."))->i, -1);
  EXPECT_EQ(U(std::string("\x80\x02\x8a\x06\x00\x00\x00\x00\x00\x01.", 11))->i, int64_t{1} << 40);
  EXPECT_EQ(U(std::string("\x80\x02\x8a\x08\x00\x00\x00\x00\x00\x00\x00\x80.", 13))->i,
            std::numeric_limits<int64_t>::min());
  EXPECT_EQ(U(std::string("\x80\x02\x8b\x02\x00\x00\x00\x01\x01.", 10))->i, 257);
  // 2**63 needs 9 bytes: refused with the reason.
  EXPECT_THROW_WITH(U(std::string("\x80\x02\x8a\x09\x00\x00\x00\x00\x00\x00\x00\x80\x00.", 14)), "test.pkl",
                    "does not fit in 64 bits", "LONG1");
  // 9 bytes whose 9th is sign extension still fit.
  EXPECT_EQ(U(std::string("\x80\x02\x8a\x09\xfe\xff\xff\xff\xff\xff\xff\xff\xff.", 14))->i, -2);
}

TEST(Unpickle, FloatsStringsBytes) {
  EXPECT_DOUBLE_EQ(U(B("\x80\x02G\x3f\xf8\x00\x00\x00\x00\x00\x00."))->f, 1.5);
  EXPECT_DOUBLE_EQ(U(B("F-2.25\n."))->f, -2.25);
  EXPECT_EQ(U(B("\x80\x02X\x03\x00\x00\x00" "abc."))->s, "abc");
  EXPECT_EQ(U(B("\x80\x04\x8c\x02\xc3\xa9."))->s, "\xc3\xa9");
  EXPECT_EQ(U(B("\x80\x04\x8d\x01\x00\x00\x00\x00\x00\x00\x00z."))->s, "z");
  EXPECT_EQ(U(B("Vcaf\\u00e9\n."))->s, "caf\xc3\xa9");  // raw-unicode-escape
  EXPECT_EQ(U(B("Vx\xe9\n."))->s, "x\xc3\xa9");         // a latin-1 byte is its code point
  EXPECT_EQ(U(B("S'a\\nb'\n."))->s, "a\nb");
  EXPECT_EQ(U(B("U\x02hi."))->s, "hi");
  EXPECT_EQ(U(B("T\x01\x00\x00\x00\xff."))->kind, Kind::kBytes);  // non-ASCII Python 2 str stays bytes
  const ValuePtr b = U(std::string("\x80\x03" "C\x03\x00\x01\x02.", 8));
  EXPECT_EQ(b->kind, Kind::kBytes);
  EXPECT_EQ(b->s, std::string("\x00\x01\x02", 3));
  EXPECT_EQ(U(B("\x80\x03" "B\x02\x00\x00\x00hi."))->s, "hi");
  EXPECT_EQ(U(B("\x80\x04\x8e\x01\x00\x00\x00\x00\x00\x00\x00q."))->s, "q");
  EXPECT_EQ(U(B("\x80\x05\x96\x02\x00\x00\x00\x00\x00\x00\x00" "ab."))->kind, Kind::kBytes);
  // Python 3 bytes at protocol 2: _codecs.encode('\xff', 'latin1').
  const ValuePtr e = U(B("\x80\x02" "c_codecs\nencode\nq\x00X\x02\x00\x00\x00\xc3\xbfq\x01X\x06\x00\x00\x00latin1q\x02\x86q\x03Rq\x04."));
  EXPECT_EQ(e->kind, Kind::kBytes);
  EXPECT_EQ(e->s, "\xff");
}

TEST(Unpickle, ContainersAndMemo) {
  // [1, 2, (3,), {'k': None}] with memo puts and a get.
  const ValuePtr v = U(B("\x80\x02]q\x00(K\x01K\x02K\x03\x85q\x01}q\x02X\x01\x00\x00\x00kq\x03Nsh\x01" "e."));
  ASSERT_EQ(v->kind, Kind::kList);
  ASSERT_EQ(v->items.size(), 5u);
  EXPECT_EQ(v->items[0]->i, 1);
  EXPECT_EQ(v->items[2]->kind, Kind::kTuple);
  EXPECT_EQ(v->items[3]->kind, Kind::kDict);
  EXPECT_TRUE(v->items[3]->Find("k")->IsNone());
  EXPECT_EQ(v->items[4], v->items[2]);  // BINGET returns the same object
  // Protocol 0: (lp0\nI1\naI2\na.  and dict (dp0\nS'a'\np1\nI1\ns.
  const ValuePtr l = U(B("(lp0\nI1\naI2\na."));
  ASSERT_EQ(l->items.size(), 2u);
  EXPECT_EQ(l->items[1]->i, 2);
  EXPECT_EQ(U(B("(dp0\nS'a'\np1\nI1\ns."))->Get("a", "d")->i, 1);
  EXPECT_EQ(U(B("(S'a'\nI1\nS'b'\nI2\nd."))->Get("b", "d")->i, 2);
  EXPECT_EQ(U(B("(I1\nI2\nt."))->items.size(), 2u);
  // Sets: EMPTY_SET + ADDITEMS, FROZENSET, duplicates collapse like Python's.
  const ValuePtr s = U(B("\x80\x04\x8f\x94(K\x01K\x02K\x01\x90."));
  EXPECT_EQ(s->kind, Kind::kSet);
  EXPECT_EQ(s->items.size(), 2u);
  EXPECT_EQ(U(B("\x80\x04(K\x01\x91."))->kind, Kind::kSet);
  // SETITEM with an existing key replaces the value (insertion order kept).
  const ValuePtr d = U(B("\x80\x02}(K\x01K\x0aK\x02K\x14K\x01K\x1eu."));
  ASSERT_EQ(d->dict.size(), 2u);
  EXPECT_EQ(d->dict[0].second->i, 30);
  // DUP, POP, POP_MARK, MEMOIZE, LONG_BINPUT/LONG_BINGET.
  EXPECT_EQ(U(B("\x80\x02K\x01" "2" "\x86."))->items.size(), 2u);
  EXPECT_EQ(U(B("\x80\x02K\x01K\x02" "0."))->i, 1);
  EXPECT_EQ(U(B("\x80\x02K\x07(K\x01K\x02" "1."))->i, 7);
  EXPECT_EQ(U(B("\x80\x04K\x09\x94" "0h\x00."))->i, 9);
  EXPECT_EQ(U(B("\x80\x02K\x09r\x05\x01\x00\x00" "0j\x05\x01\x00\x00."))->i, 9);
  EXPECT_EQ(U(B("I3\np7\n0g7\n."))->i, 3);
  // FRAME is transparent.
  EXPECT_EQ(U(B("\x80\x04\x95\x03\x00\x00\x00\x00\x00\x00\x00K\x05."))->i, 5);
  // NONE, NEWTRUE, NEWFALSE, EMPTY_TUPLE.
  EXPECT_TRUE(U(B("\x80\x02N."))->IsNone());
  EXPECT_TRUE(U(B("\x80\x02\x88."))->b);
  EXPECT_FALSE(U(B("\x80\x02\x89."))->b);
  EXPECT_TRUE(U(B("\x80\x02)."))->items.empty());
}

TEST(Unpickle, AllowedGlobalsAreEmulated) {
  // collections.OrderedDict() + SETITEMS -> dict.
  const ValuePtr od = U(B("\x80\x02" "ccollections\nOrderedDict\n)R(X\x01\x00\x00\x00" "aK\x01u."));
  ASSERT_EQ(od->kind, Kind::kDict);
  EXPECT_EQ(od->Get("a", "od")->i, 1);
  // __builtin__.set([1, 2]) (protocol 2 sets).
  const ValuePtr s = U(B("\x80\x02" "c__builtin__\nset\n](K\x01K\x02" "e\x85R."));
  EXPECT_EQ(s->kind, Kind::kSet);
  EXPECT_EQ(s->items.size(), 2u);
  // sklearn PCA through NEWOBJ + BUILD keeps its state.
  const ValuePtr pca =
      U(B("\x80\x02" "csklearn.decomposition._pca\nPCA\n)\x81}X\x06\x00\x00\x00whiten\x88s" "b."));
  ASSERT_EQ(pca->kind, Kind::kObject);
  EXPECT_EQ(pca->object.name, "PCA");
  EXPECT_TRUE(pca->Get("whiten", "pca")->b);
  // Protocol 0/1 objects: copyreg._reconstructor(cls, object, None).
  const ValuePtr old = U(B("ccopy_reg\n_reconstructor\n(csklearn.decomposition.pca\nPCA\nc__builtin__\nobject\nNtR(dS'n'\nI3\nsb."));
  EXPECT_EQ(old->Get("n", "pca")->i, 3);
  // An extra data class given by the caller.
  UnpickleOptions opt;
  opt.source = "x.pkl";
  opt.extra_classes = {"mypkg.Thing"};
  EXPECT_EQ(Unpickle(B("\x80\x02" "cmypkg\nThing\n)\x81."), opt)->object.name, "Thing");
}

TEST(Unpickle, NumpyArrayByHand) {
  // numpy.core.multiarray._reconstruct(ndarray, (0,), b'b') + BUILD (1, (2,), dtype('<i8'), False, data).
  std::string p = B("\x80\x03" "cnumpy.core.multiarray\n_reconstruct\ncnumpy\nndarray\nK\x00\x85" "C\x01" "b\x87R"
                    "(K\x01K\x02\x85" "cnumpy\ndtype\nX\x02\x00\x00\x00i8\x89\x88\x87R"
                    "(K\x03X\x01\x00\x00\x00<NNNJ\xff\xff\xff\xffJ\xff\xff\xff\xffK\x00tb\x89" "C\x10");
  p += std::string("\x05\x00\x00\x00\x00\x00\x00\x00\xfb\xff\xff\xff\xff\xff\xff\xff", 16);
  p += "tb.";
  const ValuePtr v = U(p);
  ASSERT_EQ(v->kind, Kind::kNdArray);
  EXPECT_EQ(v->array.dtype, "<i8");
  EXPECT_EQ(v->array.shape, (std::vector<int64_t>{2}));
  EXPECT_EQ(v->array.ToInt64s("a"), (std::vector<int64_t>{5, -5}));
  // The same data with a wrong byte count is refused, naming the expected size.
  std::string bad = p;
  bad.replace(bad.find("C\x10"), 2, "C\x0f");
  bad.erase(bad.size() - 4, 1);
  EXPECT_THROW_WITH(U(bad), "needs 16 bytes", "test.pkl");
}

TEST(Unpickle, RefusesForbiddenGlobals) {
  EXPECT_THROW_WITH(U(B("cos\nsystem\n(S'echo hi'\ntR."), "evil.pkl"), "'os.system'", "evil.pkl", "byte 0",
                    "not allowed");
  EXPECT_THROW_WITH(U(B("\x80\x02" "cbuiltins\neval\nX\x01\x00\x00\x00" "1\x85R."), "evil.pkl"), "'builtins.eval'",
                    "byte 2");
  EXPECT_THROW_WITH(U(B("\x80\x02" "c__builtin__\neval\n."), "e.pkl"), "'__builtin__.eval'");
  EXPECT_THROW_WITH(U(B("\x80\x02" "cposix\nsystem\n."), "e.pkl"), "'posix.system'");
  EXPECT_THROW_WITH(U(B("\x80\x04\x8c\nsubprocess\x8c\x05Popen\x93."), "e.pkl"), "'subprocess.Popen'", "STACK_GLOBAL",
                    "byte 21");
  // Nested deep inside a structure: the offset points at the GLOBAL.
  EXPECT_THROW_WITH(U(B("\x80\x02}(X\x01\x00\x00\x00" "a](K\x01" "cos\nsystem\ne" "u."), "nested.pkl"), "'os.system'",
                    "nested.pkl", "byte 14");
  // REDUCE on something that is not a callable global.
  EXPECT_THROW_WITH(U(B("\x80\x02X\x01\x00\x00\x00" "f)R.")), "REDUCE on a str");
  // REDUCE on an allowed global that is not callable in the emulation.
  EXPECT_THROW_WITH(U(B("\x80\x02" "ctorch\nFloatStorage\n)R.")), "calling 'torch.FloatStorage' is not supported");
  // A class that is allowed only as data cannot be built through _reconstructor unless it is a data class.
  EXPECT_THROW_WITH(U(B("ccopy_reg\n_reconstructor\n(ccollections\nOrderedDict\nc__builtin__\nobject\nNtR.")),
                    "_reconstructor of global collections.OrderedDict");
  // Persistent ids without a loader, extension codes, out-of-band buffers.
  EXPECT_THROW_WITH(U(B("\x80\x02K\x01Q.")), "persistent id");
  EXPECT_THROW_WITH(U(B("\x80\x02\x82\x01.")), "extension registry");
  EXPECT_THROW_WITH(U(B("\x80\x05\x97.")), "out-of-band");
}

TEST(Unpickle, MalformedInput) {
  EXPECT_THROW_WITH(U(B("\x80\x02K\x05"), "t.pkl"), "t.pkl", "without STOP");
  EXPECT_THROW_WITH(U(B("\x80\x02X\x10\x00\x00\x00" "ab."), "t.pkl"), "truncated", "byte 2");
  EXPECT_THROW_WITH(U(B("\x80\x02" "a.")), "stack underflow");
  EXPECT_THROW_WITH(U(B("\x80\x02h\x03.")), "memo key 3");
  EXPECT_THROW_WITH(U(B("\x80\x02u.")), "no MARK");
  EXPECT_THROW_WITH(U(B("\x80\x02\xff.")), "unknown opcode 0xff");
  EXPECT_THROW_WITH(U(B("\x80\x09.")), "protocol 9");
  EXPECT_THROW_WITH(U(B("\x80\x02K\x01K\x02" "a.")), "APPEND to a int");
  EXPECT_THROW_WITH(U(B(".")), "STOP with an empty stack");
  EXPECT_THROW_WITH(U(B("Ixyz\n.")), "malformed integer");
}

// Every prefix of real pickles, and random corruptions, must fail cleanly (InputError) or parse: never
// crash. Run under -DVPRBENCH_SANITIZE=ON this also checks for undefined behaviour.
TEST(Unpickle, FuzzTruncationsAndCorruptions) {
  std::vector<std::string> seeds;
  for (const char* f : {"pca_f32_p4.pkl", "pca_f64_p2.pkl", "mixed_p0.pkl", "mixed_p5.pkl", "gnd_small.pkl"})
    seeds.push_back(ReadFile(Data(f)));
  std::mt19937 rng(12345);
  int parsed = 0, refused = 0;
  for (const std::string& s : seeds) {
    for (size_t n = 0; n < s.size(); ++n) {
      try {
        U(std::string_view(s).substr(0, n));
        ++parsed;
      } catch (const InputError&) {
        ++refused;
      }
    }
    for (int trial = 0; trial < 300; ++trial) {
      std::string c = s;
      const int flips = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < flips; ++k) c[rng() % c.size()] = static_cast<char>(rng() & 0xff);
      try {
        U(c);
        ++parsed;
      } catch (const InputError&) {
        ++refused;
      }
    }
  }
  for (int trial = 0; trial < 2000; ++trial) {
    std::string c(1 + rng() % 64, '\0');
    for (char& ch : c) ch = static_cast<char>(rng() & 0xff);
    try {
      U(c);
      ++parsed;
    } catch (const InputError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 0);
  EXPECT_GE(parsed + refused, 2000);
}

TEST(Unpickle, DeepNestingDoesNotOverflowTheStack) {
  // 100000 nested lists: ] repeated, then APPEND each into the one below.
  const int depth = 100000;
  std::string p = "\x80\x02";
  p.append(depth, ']');
  p.append(depth - 1, 'a');
  p += '.';
  const ValuePtr v = U(p);
  EXPECT_EQ(v->kind, Kind::kList);
  // Re-pickling refuses rather than recursing without bound.
  EXPECT_THROW_WITH(Pickle(*v), "nested deeper");
}

TEST(Unpickle, MarksNestedBeyondTheLimitAreNamed) {
  std::string p = "\x80\x02";
  p.append(70000, '(');
  p += '.';
  EXPECT_THROW_WITH(U(p, "marks.pkl"), "marks.pkl", "MARKs nested more than 65536 deep");
}

TEST(Unpickle, ReferenceCycles) {
  // A list appended into itself through the memo: refused (and freed, which the sanitizer build checks).
  EXPECT_THROW_WITH(U(B("\x80\x02]q\x00h\x00" "a.")), "self-referential");
  // A cycle the result cannot reach is dropped silently; the result is intact.
  EXPECT_EQ(U(B("\x80\x02]q\x00h\x00" "a0K\x05."))->i, 5);
  // Sharing without a cycle is fine: ([], [] same object).
  const ValuePtr t = U(B("\x80\x02]q\x00h\x00\x86."));
  EXPECT_EQ(t->items[0], t->items[1]);
}

// mixed_p{0..5}.pkl: the same dict pickled by Python 3.11 at every protocol (tests/data/io/README.md).
class MixedProtocol : public ::testing::TestWithParam<int> {};

TEST_P(MixedProtocol, MatchesPython) {
  const fs::path path = Data(fmt::format("mixed_p{}.pkl", GetParam()));
  const ValuePtr d = LoadPickle(path);
  ASSERT_EQ(d->kind, Kind::kDict);
  const std::string w = path.string();
  EXPECT_TRUE(d->Get("none", w)->IsNone());
  EXPECT_EQ(d->Get("true", w)->AsInt(w), 1);
  EXPECT_EQ(d->Get("false", w)->AsInt(w), 0);
  EXPECT_EQ(d->Get("int", w)->AsInt(w), -5);
  EXPECT_EQ(d->Get("int1", w)->AsInt(w), 200);
  EXPECT_EQ(d->Get("int2", w)->AsInt(w), 60000);
  EXPECT_EQ(d->Get("big", w)->AsInt(w), int64_t{1} << 40);
  EXPECT_EQ(d->Get("neg_big", w)->AsInt(w), -(int64_t{1} << 62));
  EXPECT_DOUBLE_EQ(d->Get("float", w)->AsDouble(w), 1.25);
  EXPECT_EQ(d->Get("str", w)->AsStr(w), "h\xc3\xa9llo\n\\ \"q\"");
  EXPECT_EQ(d->Get("bytes", w)->kind, Kind::kBytes);
  EXPECT_EQ(d->Get("bytes", w)->s, std::string("\x00\xff\\\n", 4));
  const auto& t = d->Get("tuple", w)->AsSeq(w);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1]->AsStr(w), "a");
  EXPECT_EQ(d->Get("list", w)->AsSeq(w).size(), 3u);
  EXPECT_EQ(d->Get("set", w)->kind, Kind::kSet);
  EXPECT_EQ(d->Get("set", w)->items.size(), 2u);
  EXPECT_EQ(d->Get("frozenset", w)->items.size(), 1u);
  EXPECT_DOUBLE_EQ(d->Get("nested", w)->Get("a", w)->AsSeq(w)[1]->Get("b", w)->AsDouble(w), 2.5);
  const NdArray& arr = d->Get("arr", w)->AsArray(w);
  EXPECT_EQ(arr.dtype, "<i4");
  EXPECT_EQ(arr.ToInt64s(w), (std::vector<int64_t>{0, 1, 2}));
  const ValuePtr f32 = d->Get("np_f32", w);  // numpy scalar -> 0-d array
  EXPECT_EQ(f32->AsArray(w).dtype, "<f4");
  EXPECT_TRUE(f32->array.shape.empty());
  EXPECT_DOUBLE_EQ(f32->AsDouble(w), 2.5);
  EXPECT_EQ(d->Get("np_i64", w)->AsInt(w), -7);
  EXPECT_EQ(d->Get("bytearray", w)->s, "ab");
  const auto& shared = d->Get("shared", w)->AsSeq(w);
  ASSERT_EQ(shared.size(), 2u);
  EXPECT_EQ(shared[0], shared[1]);  // memoized: one object
  EXPECT_EQ(shared[0]->AsSeq(w)[1]->AsInt(w), 8);
}

INSTANTIATE_TEST_SUITE_P(Protocols, MixedProtocol, ::testing::Range(0, 6));

TEST(Unpickle, RevisitopStyleGroundTruth) {
  const fs::path path = Data("gnd_small.pkl");
  const ValuePtr g = LoadPickle(path);
  const std::string w = path.string();
  const auto& im = g->Get("imlist", w)->AsSeq(w);
  ASSERT_EQ(im.size(), 4u);
  EXPECT_EQ(im[3]->AsStr(w), "db_d");
  EXPECT_EQ(g->Get("qimlist", w)->AsSeq(w)[1]->AsStr(w), "q_1");
  const auto& gnd = g->Get("gnd", w)->AsSeq(w);
  ASSERT_EQ(gnd.size(), 2u);
  EXPECT_EQ(gnd[0]->Get("easy", w)->AsArray(w).ToInt64s(w), (std::vector<int64_t>{0, 2}));
  EXPECT_EQ(gnd[0]->Get("hard", w)->AsArray(w).ToInt64s(w), (std::vector<int64_t>{3}));
  EXPECT_TRUE(gnd[0]->Get("junk", w)->AsArray(w).ToInt64s(w).empty());
  EXPECT_EQ(gnd[1]->Get("junk", w)->AsArray(w).dtype, "<i8");
  EXPECT_DOUBLE_EQ(gnd[0]->Get("bbx", w)->AsSeq(w)[2]->AsDouble(w), 30.25);
  EXPECT_THROW_WITH(gnd[0]->Get("medium", "gnd[0]"), "gnd[0]", "no key 'medium'", "easy");
}

TEST(Value, TypedAccessErrorsNameTheField) {
  const ValuePtr v = Value::List({Value::Int(1)});
  EXPECT_THROW_WITH(v->AsInt("gnd.pkl: gnd[3].easy"), "gnd.pkl: gnd[3].easy", "expected an int", "list");
  EXPECT_THROW_WITH(v->AsStr("x"), "expected a str, got list");
  EXPECT_THROW_WITH(Value::Str("a")->AsArray("y"), "y: expected a numpy array, got str");
  EXPECT_THROW_WITH(Value::Int(1)->Get("k", "z"), "z: expected a dict");
}

// --- writer ------------------------------------------------------------------------------------------------

ValuePtr Sample() {
  NdArray f = NdArray::FromFloats({2, 3}, {1, 2, 3, 4, 5, 6.5f});
  NdArray objs = NdArray::FromObjects({2}, {Value::Array(NdArray::FromInt64s({2}, {4, 5})), Value::Str("x")});
  NdArray strs = NdArray::FromStrings({2}, {"ab", "caf\xc3\xa9"});
  ValuePtr shared = Value::List({Value::Int(1)});
  Object o;
  o.module = "sklearn.decomposition._pca";
  o.name = "PCA";
  o.state = Value::Dict({{Value::Str("whiten"), Value::Bool(true)}});
  return Value::Dict({
      {Value::Str("none"), Value::None()},
      {Value::Str("b"), Value::Bool(false)},
      {Value::Str("ints"), Value::List({Value::Int(0), Value::Int(255), Value::Int(256), Value::Int(65536),
                                        Value::Int(-1), Value::Int(int64_t{1} << 40), Value::Int(-(int64_t{1} << 31) - 1),
                                        Value::Int(std::numeric_limits<int64_t>::min()),
                                        Value::Int(std::numeric_limits<int64_t>::max())})},
      {Value::Str("f"), Value::Float(-0.125)},
      {Value::Str("s"), Value::Str("h\xc3\xa9llo")},
      {Value::Str("bytes"), Value::Bytes(std::string("\x00\xff", 2))},
      {Value::Str("empty_bytes"), Value::Bytes("")},
      {Value::Str("tuple"), Value::Tuple({Value::Int(1), Value::Int(2), Value::Int(3), Value::Int(4)})},
      {Value::Str("set"), Value::Set({Value::Int(3), Value::Str("z")})},
      {Value::Int(7), Value::Str("int key")},
      {Value::Str("f32"), Value::Array(f)},
      {Value::Str("objs"), Value::Array(objs)},
      {Value::Str("strs"), Value::Array(strs)},
      {Value::Str("pca"), Value::MakeObject(o)},
      {Value::Str("shared"), Value::Tuple({shared, shared})},
      {Value::Str("global"), Value::Global("torch", "FloatStorage")},
  });
}

void ExpectSample(const Value& d) {
  const std::string w = "roundtrip";
  EXPECT_TRUE(d.Get("none", w)->IsNone());
  EXPECT_EQ(d.Get("b", w)->kind, Kind::kBool);
  std::vector<int64_t> ints;
  for (const ValuePtr& x : d.Get("ints", w)->AsSeq(w)) ints.push_back(x->AsInt(w));
  EXPECT_EQ(ints, (std::vector<int64_t>{0, 255, 256, 65536, -1, int64_t{1} << 40, -(int64_t{1} << 31) - 1,
                                        std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::max()}));
  EXPECT_EQ(d.Get("f", w)->f, -0.125);
  EXPECT_EQ(d.Get("s", w)->AsStr(w), "h\xc3\xa9llo");
  EXPECT_EQ(d.Get("bytes", w)->s, std::string("\x00\xff", 2));
  EXPECT_EQ(d.Get("bytes", w)->kind, Kind::kBytes);
  EXPECT_EQ(d.Get("empty_bytes", w)->kind, Kind::kBytes);
  EXPECT_EQ(d.Get("tuple", w)->items.size(), 4u);
  EXPECT_EQ(d.Get("set", w)->kind, Kind::kSet);
  EXPECT_EQ(d.dict[9].first->AsInt(w), 7);
  const NdArray& f = d.Get("f32", w)->AsArray(w);
  EXPECT_EQ(f.dtype, "<f4");
  EXPECT_EQ(f.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(f.ToFloats(w), (std::vector<float>{1, 2, 3, 4, 5, 6.5f}));
  const NdArray& o = d.Get("objs", w)->AsArray(w);
  ASSERT_TRUE(o.is_object());
  EXPECT_EQ(o.objects[0]->AsArray(w).ToInt64s(w), (std::vector<int64_t>{4, 5}));
  EXPECT_EQ(o.objects[1]->AsStr(w), "x");
  EXPECT_EQ(d.Get("strs", w)->AsArray(w).ToStrings(w), (std::vector<std::string>{"ab", "caf\xc3\xa9"}));
  EXPECT_TRUE(d.Get("pca", w)->Get("whiten", w)->b);
  const auto& sh = d.Get("shared", w)->AsSeq(w);
  EXPECT_EQ(sh[0], sh[1]);
  EXPECT_EQ(d.Get("global", w)->s, "torch.FloatStorage");
}

class WriterProtocol : public ::testing::TestWithParam<int> {};

TEST_P(WriterProtocol, RoundTrip) {
  const ValuePtr v = Sample();
  const std::string bytes = Pickle(*v, GetParam());
  EXPECT_EQ(static_cast<uint8_t>(bytes[1]), GetParam());
  ExpectSample(*U(bytes));
  // Files: SavePickle then LoadPickle.
  const fs::path path = test::TempDir() / "sample.pkl";
  SavePickle(path, *v, GetParam());
  ExpectSample(*LoadPickle(path));
}

INSTANTIATE_TEST_SUITE_P(Protocols, WriterProtocol, ::testing::Values(2, 3, 4));

TEST(Pickle, MatchesPythonOpcodes) {
  // pickle.dumps([1, 'a', 'a'], 2) when the two 'a' are one object; here two distinct Values.
  EXPECT_EQ(Pickle(*Value::List({Value::Int(1), Value::Str("a")}), 2),
            B("\x80\x02]q\x00(K\x01X\x01\x00\x00\x00" "aq\x01" "e."));
  // pickle.dumps({'k': 300}, 4) == b'\x80\x04\x95\x0b\x00...}\x94\x8c\x01k\x94M,\x01s.'
  EXPECT_EQ(Pickle(*Value::Dict({{Value::Str("k"), Value::Int(300)}}), 4),
            std::string("\x80\x04\x95\x0b\x00\x00\x00\x00\x00\x00\x00}\x94\x8c\x01k\x94M,\x01s.", 22));
  // Python 3 bytes at protocol 2: _codecs.encode('\xff', 'latin1').
  EXPECT_EQ(Pickle(*Value::Bytes("\xff"), 2),
            B("\x80\x02" "c_codecs\nencode\nq\x00X\x02\x00\x00\x00\xc3\xbfq\x01X\x06\x00\x00\x00latin1q\x02\x86q\x03Rq\x04."));
  EXPECT_THROW_WITH(Pickle(*Value::Int(1), 5), "protocol 5");
}

TEST(Pickle, LargeProtocol4PicklesUseSeveralFrames) {
  std::vector<ValuePtr> items;
  for (int i = 0; i < 30000; ++i) items.push_back(Value::Int(1000 + i));
  NdArray big = NdArray::FromFloats({70000}, std::vector<float>(70000, 0.5f));
  const ValuePtr v = Value::Tuple({Value::List(items), Value::Array(big)});
  const std::string bytes = Pickle(*v, 4);
  size_t frames = 0;
  for (size_t at = bytes.find('\x95'); at != std::string::npos; at = bytes.find('\x95', at + 1)) ++frames;
  EXPECT_GE(frames, 2u);
  const ValuePtr r = U(bytes);
  EXPECT_EQ(r->items[0]->items.size(), 30000u);
  EXPECT_EQ(r->items[0]->items[29999]->i, 30999);
  EXPECT_EQ(r->items[1]->array.ToFloats("big")[69999], 0.5f);
}

TEST(NdArray, ConversionsAndFortranOrder) {
  NdArray a;
  a.dtype = "<f8";
  a.shape = {2, 3};
  a.fortran_order = true;
  const std::vector<double> col_major = {0, 3, 1, 4, 2, 5};  // the array [[0,1,2],[3,4,5]] in F order
  a.data.assign(reinterpret_cast<const char*>(col_major.data()), 48);
  EXPECT_EQ(a.ToDoubles("a"), (std::vector<double>{0, 1, 2, 3, 4, 5}));
  EXPECT_THROW_WITH(a.ToInt64s("a"), "not an integer type");
  NdArray be;
  be.dtype = ">i4";
  be.shape = {2};
  be.data = std::string("\x00\x00\x01\x00\xff\xff\xff\xfe", 8);
  EXPECT_EQ(be.ToInt64s("be"), (std::vector<int64_t>{256, -2}));
  NdArray h;
  h.dtype = "<f2";
  h.shape = {3};
  h.data = std::string("\x00\x3c\x00\xc0\x01\x00", 6);  // 1, -2, smallest subnormal
  const std::vector<double> hv = h.ToDoubles("h");
  EXPECT_EQ(hv[0], 1.0);
  EXPECT_EQ(hv[1], -2.0);
  EXPECT_EQ(hv[2], std::ldexp(1.0, -24));
  NdArray s;
  s.dtype = "|S3";
  s.shape = {2};
  s.data = std::string("ab\0xyz", 6);
  EXPECT_EQ(s.ToStrings("s"), (std::vector<std::string>{"ab", "xyz"}));
  EXPECT_THROW_WITH(s.ToDoubles("names.npy"), "names.npy", "|S3", "cannot be converted");
  NdArray u;
  u.dtype = "<u8";
  u.shape = {1};
  u.data = std::string(8, '\xff');
  EXPECT_THROW_WITH(u.ToInt64s("u"), "does not fit in int64");
  NdArray c;
  c.dtype = "<f4";
  c.shape = {3};
  c.data = std::string(8, '\0');
  EXPECT_THROW_WITH(c.ToFloats("c.npy"), "c.npy", "needs 12 bytes", "has 8");
  EXPECT_THROW_WITH(ParseDescr("<f4,<i8", "d"), "unsupported dtype");
}

}  // namespace
}  // namespace vpr::py
