#include "lcgi/precompute/visibilitycompression.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <functional>

#include "lcgi/precompute/dartthrower.h"
#include "lcgi/precompute/testscenes.h"
#include "lcgi/precompute/visibility.h"
#include "lcgi/util/error.h"
#include "lcgi/util/rng.h"

namespace lcgi {
namespace {

BitMatrix Random(uint32_t rows, uint32_t cols, float density, uint64_t seed) {
  Rng rng(seed);
  BitMatrix m(rows, cols);
  for (uint32_t r = 0; r < rows; ++r)
    for (uint32_t c = 0; c < cols; ++c) m.Set(r, c, rng.NextFloat() < density);
  return m;
}

/// Rows that are a few prototypes with a little noise: what coherent visibility looks like.
BitMatrix Clustered(uint32_t rows, uint32_t cols, uint64_t seed) {
  Rng rng(seed);
  const BitMatrix prototypes = Random(8, cols, 0.5f, seed + 1);
  BitMatrix m(rows, cols);
  for (uint32_t r = 0; r < rows; ++r) {
    const uint32_t p = rng.NextBelow(8);
    for (uint32_t c = 0; c < cols; ++c)
      m.Set(r, c, prototypes.Test(p, c) != (rng.NextFloat() < 0.01f));
  }
  return m;
}

/// Rows of a few long runs of ones (run boundaries at the first and the last column too), with a
/// shifted boundary now and then: many base words all zeros or all ones, as in real visibility.
BitMatrix Runs(uint32_t rows, uint32_t cols, uint64_t seed) {
  Rng rng(seed);
  BitMatrix m(rows, cols);
  for (uint32_t r = 0; r < rows; ++r) {
    bool on = rng.NextBelow(2) == 0;
    for (uint32_t c = 0; c < cols; ++c) {
      if (rng.NextBelow(r % 3 == 0 ? 300 : 40) == 0) on = !on;
      m.Set(r, c, on || c == cols - 1);
    }
  }
  return m;
}

BitMatrix Real() {
  const Scene scene = testscenes::RoomWithBox();
  const RayTracer tracer(scene);
  const std::vector<DartSource> sources = MakeDartSources(tracer, {});
  const PoissonSet points = ThrowDarts(tracer, sources, 0.2f, {});
  const PoissonSet vpls = ThrowDarts(tracer, sources, 0.3f, {});
  return ComputeVisibility(tracer, points.points, vpls.points);
}

/// Checks AnyInRange (and Test) of a scheme against the raw bits on ranges of every kind.
void ExpectSameQueries(const BitMatrix& m,
                       const std::function<bool(uint32_t, uint32_t, uint32_t)>& any,
                       uint64_t seed) {
  Rng rng(seed);
  const uint32_t cols = m.cols();
  for (uint32_t r = 0; r < m.rows(); ++r) {
    const BitRow row(m.words().data() + size_t{r} * m.stride(), cols);  // also without columns
    ASSERT_EQ(any(r, 0, cols), row.AnyInRange(0, cols)) << "row " << r;
    for (int i = 0; i < 40 && cols > 0; ++i) {
      uint32_t b = rng.NextBelow(cols + 1), e = rng.NextBelow(cols + 1);
      if (i % 4 == 0) e = std::min(cols, b + 1);                  // single bits
      if (i % 4 == 1) e = std::min(cols, b + rng.NextBelow(70));  // short, across words
      if (b > e) std::swap(b, e);
      ASSERT_EQ(any(r, b, e), row.AnyInRange(b, e)) << "row " << r << " [" << b << ", " << e << ")";
    }
  }
}

struct Case {
  const char* name;
  BitMatrix m;
};

std::vector<Case> Cases() {
  std::vector<Case> cases;
  cases.push_back({"random", Random(150, 333, 0.5f, 1)});
  cases.push_back({"sparse", Random(150, 700, 0.01f, 2)});
  cases.push_back({"dense", Random(150, 700, 0.99f, 3)});
  cases.push_back({"clustered", Clustered(300, 1000, 4)});
  cases.push_back({"all zero", BitMatrix(40, 129)});
  cases.push_back({"narrow", Random(60, 5, 0.5f, 6)});
  cases.push_back({"no rows", BitMatrix(0, 64)});
  cases.push_back({"no columns", BitMatrix(10, 0)});
  cases.push_back({"real", Real()});
  cases.push_back({"one column", Random(50, 1, 0.5f, 13)});
  BitMatrix ones(40, 129), ones128(30, 128);
  for (uint32_t r = 0; r < 40; ++r)
    for (uint32_t c = 0; c < 129; ++c) ones.Set(r, c, true);
  for (uint32_t r = 0; r < 30; ++r)
    for (uint32_t c = 0; c < 128; ++c) ones128.Set(r, c, true);
  cases.push_back({"all ones", std::move(ones)});
  cases.push_back({"all ones, 128 columns", std::move(ones128)});
  cases.push_back({"runs", Runs(200, 1000, 14)});
  cases.push_back({"runs, 4096 columns", Runs(100, 4096, 15)});
  cases.push_back({"runs, 8000 columns", Runs(30, 8000, 23)});
  return cases;
}

TEST(VisibilityCompression, ThesisSchemeRoundTripsBitExact) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    for (uint32_t block : {0u, 8u, 32u, 64u})
      for (uint32_t h : {0u, 3u, 64u}) {
        CompressionOptions o;
        o.blockBits = block;
        o.maxDistance = h;
        const CompressedVisibility v = CompressedVisibility::Compress(c.m, o);
        ASSERT_EQ(v.rows(), c.m.rows());
        ASSERT_EQ(v.cols(), c.m.cols());
        ASSERT_TRUE(v.Decode() == c.m) << "block " << block << ", h " << h;
        ExpectSameQueries(
            c.m, [&](uint32_t r, uint32_t b, uint32_t e) { return v.AnyInRange(r, b, e); },
            block * 100 + h);
        for (uint32_t r = 0; r < c.m.rows(); r += 7)
          for (uint32_t col = 0; col < c.m.cols(); col += 3)
            ASSERT_EQ(v.Test(r, col), c.m.Test(r, col));
      }
  }
}

// Row views: one view per row answers every range as the raw bits do. Exhaustive (every
// [begin, end), end past the columns too) on the first rows of the narrower cases; every begin
// with the lengths 1 to 130 (one word, across words) on the first rows of the wider ones; the
// ranges of ExpectSameQueries on all rows.
TEST(VisibilityCompression, RowViewsMatchRawBitsOnEveryRange) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    for (uint32_t block : {0u, 8u, 64u}) {
      CompressionOptions o;
      o.blockBits = block;
      const CompressedVisibility v = CompressedVisibility::Compress(c.m, o);
      const uint32_t cols = c.m.cols();
      for (uint32_t r = 0; r < std::min(c.m.rows(), 6u); ++r) {
        const BitRow raw(c.m.words().data() + size_t{r} * c.m.stride(), cols);
        const CompressedVisibility::RowView view = v.Row(r);
        for (uint32_t b = 0; b <= cols; ++b)
          for (uint32_t e = b; e <= (cols <= 333 ? cols + 1 : std::min(cols, b + 130)); ++e)
            ASSERT_EQ(view.AnyInRange(b, e), raw.AnyInRange(b, std::min(e, cols)))
                << "row " << r << " [" << b << ", " << e << "), block " << block;
        for (uint32_t col = 0; col < cols; ++col) ASSERT_EQ(view.Test(col), raw.Test(col));
      }
      ExpectSameQueries(
          c.m, [&](uint32_t r, uint32_t b, uint32_t e) { return v.Row(r).AnyInRange(b, e); },
          block + 7);
    }
  }
}

TEST(VisibilityCompression, RoaringRoundTripsBitExact) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    for (auto mode : {RoaringVisibility::Mode::kRows, RoaringVisibility::Mode::kDeltas}) {
      const RoaringVisibility v = RoaringVisibility::Compress(c.m, mode);
      ASSERT_TRUE(v.Decode() == c.m);
      ExpectSameQueries(
          c.m, [&](uint32_t r, uint32_t b, uint32_t e) { return v.AnyInRange(r, b, e); }, 9);
      RoaringVisibility moved = std::move(const_cast<RoaringVisibility&>(v));
      EXPECT_TRUE(moved.Decode() == c.m);
    }
  }
}

/// Bits of the thesis' BC signature (Figure 3.6) of a vector: per block one flag bit, and for a
/// block with n > 0 ones n - 1 ones and a zero plus n indices of log2(b) bits; nothing for a
/// zero vector.
uint64_t ThesisBcBits(const std::vector<bool>& v, uint32_t b) {
  const uint32_t logB = static_cast<uint32_t>(std::countr_zero(b));
  uint64_t bits = 0;
  bool any = false;
  for (size_t k = 0; k * b < v.size(); ++k) {
    uint32_t n = 0;
    for (size_t i = k * b; i < std::min(v.size(), (k + 1) * b); ++i) n += v[i];
    bits += 1 + (n ? n + n * logB : 0);
    any |= n > 0;
  }
  return any ? bits : 0;
}

/// Bytes of the bases in the dictionary layout, counted from the matrix: per word position the
/// distinct base words that are neither zero nor all ones within the columns (8 bytes each) and
/// its start (8 bytes, one more for the end); two bits per base and word; an index of
/// ceil(log2 (largest dictionary)) bits per dictionary word of a base; a 64-bit start per base
/// and one more.
uint64_t DictionaryBaseBytes(const BitMatrix& m, const RowClustering& c, uint64_t* dictWords,
                             uint64_t* baseDictWords) {
  uint64_t words = 0, used = 0, largest = 0;
  for (uint32_t w = 0; w < m.stride(); ++w) {
    std::vector<uint64_t> distinct;
    for (uint32_t b = 0; b < c.baseRows.size(); ++b) {
      uint64_t x = 0, ones = 0;
      for (uint32_t i = 0; i < 64 && w * 64 + i < m.cols(); ++i) {
        x |= uint64_t{m.Test(c.baseRows[b], w * 64 + i)} << i;
        ones |= uint64_t{1} << i;
      }
      if (x == 0 || x == ones) continue;
      ++used;
      if (std::find(distinct.begin(), distinct.end(), x) == distinct.end()) distinct.push_back(x);
    }
    words += distinct.size();
    largest = std::max<uint64_t>(largest, distinct.size());
  }
  *dictWords = words, *baseDictWords = used;
  const uint64_t indexBits = largest > 1 ? std::bit_width(largest - 1) : 0;
  const uint64_t kinds = c.baseRows.size() * uint64_t{m.stride()};
  return (m.stride() + 1 + words + c.baseRows.size() + 1) * 8 + 2 * ((kinds + 63) / 64) * 8 +
         (used * indexBits + 63) / 64 * 8;
}

TEST(VisibilityCompression, SizeIsTheThesisBitBlockSize) {
  for (const Case& k : {Case{"clustered", Clustered(2000, 2048, 7)},
                        Case{"runs", Runs(300, 1000, 22)}, Case{"real", Real()}}) {
    SCOPED_TRACE(k.name);
    const BitMatrix& m = k.m;
    const CompressedVisibility v = CompressedVisibility::Compress(m);
    // Rows: per row the BC signature of its XOR delta (empty when the row equals its base), a
    // packed base index of ceil(log2 B) bits and a 32-bit stream offset, a 64-bit anchor per 64
    // rows. Bases: DictionaryBaseBytes.
    const RowClustering c = ClusterRows(m, v.maxDistance());
    uint64_t bits = 0;
    for (uint32_t r = 0; r < m.rows(); ++r) {
      std::vector<bool> delta(m.cols());
      for (uint32_t i = 0; i < m.cols(); ++i)
        delta[i] = m.Test(r, i) != m.Test(c.baseRows[c.rowBase[r]], i);
      bits += ThesisBcBits(delta, v.blockBits());
    }
    uint64_t dictWords = 0, baseDictWords = 0;
    const uint64_t baseBytes = DictionaryBaseBytes(m, c, &dictWords, &baseDictWords);
    const uint64_t indexBits =
        m.rows() * static_cast<uint64_t>(std::bit_width(c.baseRows.size() - 1));
    EXPECT_EQ(v.baseCount(), c.baseRows.size());
    EXPECT_EQ(v.deltaBits(), bits);
    EXPECT_EQ(v.dictionaryWords(), dictWords);
    EXPECT_EQ(v.dictionaryBaseWords(), baseDictWords);
    EXPECT_EQ(v.BaseBytes(), baseBytes);
    EXPECT_EQ(v.SizeInBytes(), baseBytes + (indexBits + 63) / 64 * 8 + (m.rows() + 1) * 4 +
                                   (m.rows() / 64 + 1) * 8 + (bits + 63) / 64 * 8);
  }
  // 8 prototypes with 1% noise: about 40 differing bits between two rows of one prototype,
  // 344 of 2048 bits with 32-bit blocks; the bases are few.
  const CompressedVisibility v = CompressedVisibility::Compress(Clustered(2000, 2048, 7));
  EXPECT_GT(static_cast<double>(v.RawBytes()) / static_cast<double>(v.SizeInBytes()), 4.0);
  EXPECT_LT(v.baseCount(), 100u);
  // Random rows cannot be clustered: every row becomes a base.
  const CompressedVisibility rv = CompressedVisibility::Compress(Random(200, 2048, 0.5f, 8));
  EXPECT_EQ(rv.baseCount(), 200u);
}

TEST(VisibilityCompression, ClusteringKeepsRowsWithinH) {
  const BitMatrix m = Clustered(500, 512, 10);
  for (uint32_t h : {1u, 5u, 12u, 40u}) {
    const RowClustering c = ClusterRows(m, h);
    ASSERT_EQ(c.rowBase.size(), m.rows());
    for (uint32_t r = 0; r < m.rows(); ++r) {
      const uint32_t base = c.baseRows[c.rowBase[r]];
      ASSERT_LE(base, r);  // bases are earlier rows (or the row itself)
      uint32_t d = 0;
      for (uint32_t w = 0; w < m.stride(); ++w)
        d += std::popcount(m.RowWords(r)[w] ^ m.RowWords(base)[w]);
      ASSERT_LE(d, h);
    }
    // A row becomes a base only when no earlier base is within h.
    for (uint32_t b = 0; b < c.baseRows.size(); ++b)
      for (uint32_t a = 0; a < b; ++a) {
        uint32_t d = 0;
        for (uint32_t w = 0; w < m.stride(); ++w)
          d += std::popcount(m.RowWords(c.baseRows[a])[w] ^ m.RowWords(c.baseRows[b])[w]);
        ASSERT_GT(d, h);
      }
  }
}

TEST(VisibilityCompression, SerialisationRoundTrips) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    const CompressedVisibility v = CompressedVisibility::Compress(c.m);
    std::vector<uint8_t> bytes;
    v.Serialize(bytes);
    const CompressedVisibility back = CompressedVisibility::Deserialize(bytes, "test");
    EXPECT_TRUE(back == v);
    EXPECT_TRUE(back.Decode() == c.m);
  }
}

TEST(VisibilityCompression, BadBytesAreRefusedNeverCrash) {
  const CompressedVisibility v = CompressedVisibility::Compress(Clustered(300, 500, 11));
  std::vector<uint8_t> bytes;
  v.Serialize(bytes);
  // Every truncation is refused.
  for (size_t n = 0; n < bytes.size(); n += std::max<size_t>(1, bytes.size() / 300))
    EXPECT_THROW((void)CompressedVisibility::Deserialize(std::span(bytes.data(), n), "test"),
                 Error);
  // A flipped byte is refused or gives a matrix that decodes and answers queries in bounds.
  Rng rng(12);
  int refused = 0;
  for (int i = 0; i < 400; ++i) {
    std::vector<uint8_t> bad = bytes;
    bad[rng.NextBelow(static_cast<uint32_t>(bad.size()))] ^=
        static_cast<uint8_t>(1 + rng.NextBelow(255));
    try {
      const CompressedVisibility w = CompressedVisibility::Deserialize(bad, "test");
      const BitMatrix m = w.Decode();
      for (uint32_t r = 0; r < w.rows(); ++r) (void)w.AnyInRange(r, 0, w.cols());
      EXPECT_EQ(m.rows(), w.rows());
    } catch (const Error& e) {
      ++refused;
      EXPECT_EQ(std::string(e.what()).rfind("test: ", 0), 0u) << e.what();
    }
  }
  EXPECT_GT(refused, 0);
}

/// Where the sections of a serialised CompressedVisibility start (docs/cache-format.md).
struct Layout {
  uint32_t stride = 0, bases = 0, wordIndexBits = 0;
  uint64_t dictWords = 0, indexWords = 0, kindWords = 0;
  size_t dictStart = 56, dict = 0, dictBits = 0, onesBits = 0, indices = 0;
};
Layout LayoutOf(const std::vector<uint8_t>& bytes) {
  Layout l;
  uint32_t cols = 0;
  std::memcpy(&cols, bytes.data() + 4, 4);
  std::memcpy(&l.bases, bytes.data() + 16, 4);
  std::memcpy(&l.wordIndexBits, bytes.data() + 28, 4);
  std::memcpy(&l.dictWords, bytes.data() + 32, 8);
  std::memcpy(&l.indexWords, bytes.data() + 40, 8);
  l.stride = (cols + 63) / 64;
  l.kindWords = (uint64_t{l.bases} * l.stride + 63) / 64;
  l.dict = l.dictStart + (l.stride + 1) * 8;
  l.dictBits = l.dict + l.dictWords * 8;
  l.onesBits = l.dictBits + l.kindWords * 8;
  l.indices = l.onesBits + l.kindWords * 8;
  return l;
}

TEST(VisibilityCompression, BadHeaderFieldsAndBaseSectionsAreRefused) {
  const CompressedVisibility v = CompressedVisibility::Compress(Runs(100, 300, 16));
  std::vector<uint8_t> bytes;
  v.Serialize(bytes);
  auto refused = [&](size_t offset, uint32_t value, const char* what) {
    std::vector<uint8_t> bad = bytes;
    std::memcpy(bad.data() + offset, &value, 4);
    try {
      (void)CompressedVisibility::Deserialize(bad, "test");
      ADD_FAILURE() << what << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  refused(12, 7, "delta block size 7");
  refused(20, v.baseCount() > 1 ? 31 : 1, "-bit base indices");
  refused(24, 7, "offset groups");
  refused(28, 33, "33-bit dictionary indices");
  refused(28, v.wordIndexBits() + 1, "-bit dictionary indices for");
  // Lengths whose byte counts overflow 64 bits (found by the cache fuzz target).
  for (size_t offset : {size_t{32}, size_t{40}, size_t{48}}) {
    std::vector<uint8_t> bad = bytes;
    const uint64_t words = (uint64_t{1} << 61) + 1;  // x 8 bytes wraps to 8
    std::memcpy(bad.data() + offset, &words, 8);
    EXPECT_THROW((void)CompressedVisibility::Deserialize(bad, "test"), Error);
  }
  // Flipped bits in the base sections (dictionary starts, dictionaries, word kinds, indices)
  // are refused or give a matrix that decodes and answers queries in bounds.
  const Layout l = LayoutOf(bytes);
  ASSERT_GT(l.dictWords, 0u);
  const size_t first = l.dictStart, size = l.indices + l.indexWords * 8 - l.dictStart;
  Rng rng(18);
  int refusedFlips = 0;
  for (int i = 0; i < 600; ++i) {
    std::vector<uint8_t> bad = bytes;
    bad[first + rng.NextBelow(static_cast<uint32_t>(size))] ^=
        static_cast<uint8_t>(1u << rng.NextBelow(8));
    try {
      const CompressedVisibility w = CompressedVisibility::Deserialize(bad, "test");
      const BitMatrix m = w.Decode();
      for (uint32_t r = 0; r < w.rows(); ++r) {
        (void)w.AnyInRange(r, 0, w.cols());
        (void)w.AnyInRange(r, 70, 200);
        (void)w.Test(r, 250);
      }
      EXPECT_FALSE(m == v.Decode());  // a changed base that loads is another matrix
    } catch (const Error& e) {
      ++refusedFlips;
      EXPECT_EQ(std::string(e.what()).rfind("test: ", 0), 0u) << e.what();
    }
  }
  EXPECT_GT(refusedFlips, 0);
}

TEST(VisibilityCompression, CorruptDictionaryIndicesAreRefused) {
  // Every dictionary index set in turn to its word position's dictionary size (one past its
  // last word, when the index width holds it): each is refused by name.
  for (const Case& k :
       {Case{"runs", Runs(60, 300, 17)}, Case{"random", Random(40, 200, 0.5f, 19)}}) {
    SCOPED_TRACE(k.name);
    const CompressedVisibility v = CompressedVisibility::Compress(k.m);
    std::vector<uint8_t> bytes;
    v.Serialize(bytes);
    const Layout l = LayoutOf(bytes);
    ASSERT_EQ(l.wordIndexBits, v.wordIndexBits());
    ASSERT_GT(l.wordIndexBits, 0u);
    std::vector<uint64_t> starts(l.stride + 1);
    std::memcpy(starts.data(), bytes.data() + l.dictStart, starts.size() * 8);
    auto bit = [&](size_t at, uint64_t i) { return (bytes[at + i / 8] >> (i % 8)) & 1; };
    uint64_t n = 0;
    int tried = 0;
    for (uint32_t b = 0; b < l.bases; ++b)
      for (uint32_t w = 0; w < l.stride; ++w) {
        if (!bit(l.dictBits, uint64_t{b} * l.stride + w)) continue;
        const uint64_t size = starts[w + 1] - starts[w], pos = n++ * l.wordIndexBits;
        if (size >= (uint64_t{1} << l.wordIndexBits)) continue;
        std::vector<uint8_t> bad = bytes;
        for (uint32_t j = 0; j < l.wordIndexBits; ++j) {
          const uint64_t i = pos + j;
          bad[l.indices + i / 8] = static_cast<uint8_t>(
              (bad[l.indices + i / 8] & ~(1u << (i % 8))) | (((size >> j) & 1) << (i % 8)));
        }
        ++tried;
        try {
          (void)CompressedVisibility::Deserialize(bad, "test");
          ADD_FAILURE() << "base " << b << " word " << w << ": index " << size << " accepted";
        } catch (const Error& e) {
          const std::string want = "test: base " + std::to_string(b) + " word " +
                                   std::to_string(w) + ": dictionary index " +
                                   std::to_string(size) + " is past its";
          EXPECT_EQ(std::string(e.what()).rfind(want, 0), 0u) << e.what();
        }
      }
    EXPECT_EQ(n, v.dictionaryBaseWords());
    EXPECT_GT(tried, 0);
  }
}

}  // namespace
}  // namespace lcgi
