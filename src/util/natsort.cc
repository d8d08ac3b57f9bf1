#include "util/natsort.h"

#include <algorithm>

namespace vpr {
namespace {

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// One token of natsort's key: either a text run or a digit run (compared as an unsigned integer).
struct Token {
  std::string_view text;
  bool number = false;
};

// natsort's key is a tuple that alternates text and numbers and always starts with text (an empty text is
// inserted before a leading number); empty text runs elsewhere are dropped.
std::vector<Token> Tokenize(std::string_view s) {
  std::vector<Token> out;
  size_t i = 0;
  while (i < s.size()) {
    size_t j = i;
    const bool num = IsDigit(s[i]);
    while (j < s.size() && IsDigit(s[j]) == num) ++j;
    if (num && out.empty()) out.push_back({std::string_view(), false});
    out.push_back({s.substr(i, j - i), num});
    i = j;
  }
  return out;
}

int CompareNumbers(std::string_view a, std::string_view b) {
  auto strip = [](std::string_view v) {
    size_t k = 0;
    while (k + 1 < v.size() && v[k] == '0') ++k;
    return v.substr(k);
  };
  a = strip(a);
  b = strip(b);
  if (a.size() != b.size()) return a.size() < b.size() ? -1 : 1;
  const int c = a.compare(b);
  return c < 0 ? -1 : (c > 0 ? 1 : 0);
}

int CompareText(std::string_view a, std::string_view b) {
  // UTF-8 byte order equals code point order, which is how Python compares str.
  const int c = a.compare(b);
  return c < 0 ? -1 : (c > 0 ? 1 : 0);
}

}  // namespace

int NaturalCompare(std::string_view a, std::string_view b) {
  const std::vector<Token> ta = Tokenize(a), tb = Tokenize(b);
  const size_t n = std::min(ta.size(), tb.size());
  for (size_t i = 0; i < n; ++i) {
    // Positions alternate text/number identically in both keys, so kinds always agree here.
    const int c = ta[i].number && tb[i].number ? CompareNumbers(ta[i].text, tb[i].text)
                                                : CompareText(ta[i].text, tb[i].text);
    if (c != 0) return c;
  }
  if (ta.size() != tb.size()) return ta.size() < tb.size() ? -1 : 1;
  return CompareText(a, b);
}

void NaturalSort(std::vector<std::string>& names) {
  std::stable_sort(names.begin(), names.end(),
                   [](const std::string& x, const std::string& y) { return NaturalCompare(x, y) < 0; });
}

}  // namespace vpr
