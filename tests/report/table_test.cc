// Table writers on a tiny hand-made table: exact Markdown / LaTeX / CSV text, escaping, quoting, references.
#include <gtest/gtest.h>

#include "report/table.h"
#include "test_support.h"
#include "util/error.h"

namespace vpr::report {
namespace {

// Two rows; a "Baidu" group spanning R@1 and R@5, and an ungrouped storage column. Row 2's label needs
// escaping in every format and has no R@5.
ResultTable Tiny() {
  ResultTable t;
  t.columns = {{"R@1", "Baidu", Align::kRight, NumberFormat::Percent(1), Better::kHigher},
               {"R@5", "Baidu", Align::kRight, NumberFormat::Percent(1), Better::kHigher},
               {"Storage", "", Align::kRight, NumberFormat::Bytes("auto", 2), Better::kLower}};
  t.rows.push_back({"SegVLAD_o3", "", {Cell::Of(0.7241), Cell::Of(0.8966), Cell::Of(68608)}});
  t.rows.push_back({"A & B | \"50%\", #_", "", {Cell::Of(0.5), Cell{}, Cell::Of(1610612736.0)}});
  return t;
}

TEST(NumberFormat, ParsesAndPrints) {
  EXPECT_EQ(NumberFormat::Parse("pct").Format(0.7241), "72.4");
  EXPECT_EQ(NumberFormat::Parse("pct2").Format(0.123456), "12.35");
  EXPECT_EQ(NumberFormat::Parse("pct0").Format(1.0), "100");
  EXPECT_EQ(NumberFormat::Parse("f3").Format(1.23456), "1.235");
  EXPECT_EQ(NumberFormat::Parse("int").Format(129637.0), "129637");
  EXPECT_EQ(NumberFormat::Parse("GiB").Format(1.5 * 1073741824.0), "1.50");
  EXPECT_EQ(NumberFormat::Parse("MB1").Format(2.5e6), "2.5");
  EXPECT_EQ(NumberFormat::Parse("raw").Format(68224), "68224");
  EXPECT_EQ(NumberFormat::Parse("bytes").Format(68608), "67.00 KiB");
  EXPECT_EQ(NumberFormat::Parse("bytes1").Format(512), "512 B");
  EXPECT_EQ(NumberFormat::Parse("ms").Format(0.00123), "1.2");
  EXPECT_EQ(NumberFormat::Parse("s3").Format(1.5), "1.500");
  // Values that round to zero print without a minus sign.
  EXPECT_EQ(NumberFormat::Parse("pct").Format(-0.0001), "0.0");
  for (const char* s : {"pct1", "f3", "int", "text", "bytes2", "raw", "GiB3", "ms0", "s3"})
    EXPECT_EQ(NumberFormat::Parse(s).Name(), s);
  EXPECT_THROW_WITH(NumberFormat::Parse("bogus2"), "bogus2", "unknown name 'bogus'");
  EXPECT_THROW_WITH(NumberFormat::Parse("int2"), "int2", "takes no decimals");
}

TEST(NumberFormat, Deltas) {
  const NumberFormat p = NumberFormat::Percent(1);
  EXPECT_EQ(p.FormatDelta(0.007), "+0.7");
  EXPECT_EQ(p.FormatDelta(-0.0069), "-0.7");
  EXPECT_EQ(p.FormatDelta(-0.0004), "0.0");
  EXPECT_EQ(NumberFormat::Duration("ms", 1).FormatDelta(-0.0021), "-2.1");
}

TEST(Escaping, LatexCsvMarkdown) {
  EXPECT_EQ(EscapeLatex("\\ { } $ & % # _ ~ ^"),
            "\\textbackslash{} \\{ \\} \\$ \\& \\% \\# \\_ \\textasciitilde{} \\textasciicircum{}");
  EXPECT_EQ(EscapeLatex("\xce\x94 R@1, 16\xc3\x97" "16"), "$\\Delta$ R@1, 16$\\times$16");
  EXPECT_EQ(CsvField("plain text"), "plain text");
  EXPECT_EQ(CsvField("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvField("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(CsvField("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(CsvField(" padded"), "\" padded\"");
  EXPECT_EQ(CsvField(""), "");
  EXPECT_EQ(EscapeMarkdownCell("a|b\nc"), "a\\|b c");
}

TEST(Writers, Markdown) {
  const std::string expected =
      "| Method             | Baidu R@1 | Baidu R@5 |   Storage |\n"
      "| :----------------- | --------: | --------: | --------: |\n"
      "| SegVLAD_o3         |      72.4 |      89.7 | 67.00 KiB |\n"
      "| A & B \\| \"50%\", #_ |      50.0 |         - |  1.50 GiB |\n";
  EXPECT_EQ(ToMarkdown(Tiny()), expected);
}

TEST(Writers, Latex) {
  const std::string expected =
      "\\begin{tabular}{lrrr}\n"
      "\\toprule\n"
      "& \\multicolumn{2}{c}{Baidu} & \\\\\n"
      "\\cmidrule(lr){2-3}\n"
      "Method & R@1 & R@5 & Storage \\\\\n"
      "\\midrule\n"
      "SegVLAD\\_o3 & 72.4 & 89.7 & 67.00 KiB \\\\\n"
      "A \\& B | \"50\\%\", \\#\\_ & 50.0 & -- & 1.50 GiB \\\\\n"
      "\\bottomrule\n"
      "\\end{tabular}\n";
  EXPECT_EQ(ToLatex(Tiny()), expected);
}

TEST(Writers, LatexEnvironmentSectionsAndBold) {
  ResultTable t = Tiny();
  t.caption = "R@1 on 50% of Baidu_Mall";
  t.label = "tab:tiny_1";
  t.rows[1].section = "second";
  WriteOptions o;
  o.bold_best = true;
  const std::string s = ToLatex(t, o);
  EXPECT_NE(s.find("\\begin{table}[t]\n\\centering\n\\caption{R@1 on 50\\% of Baidu\\_Mall}\n\\label{tab:tiny_1}\n"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("SegVLAD\\_o3 & \\textbf{72.4} & \\textbf{89.7} & \\textbf{67.00 KiB} \\\\\n\\midrule\nA \\&"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("& 50.0 & -- & 1.50 GiB"), std::string::npos) << s;
  EXPECT_NE(s.find("\\end{tabular}\n\\end{table}\n"), std::string::npos);
}

TEST(Writers, Csv) {
  const std::string expected =
      "Method,Baidu R@1,Baidu R@5,Storage\r\n"
      "SegVLAD_o3,72.4,89.7,67.00 KiB\r\n"
      "\"A & B | \"\"50%\"\", #_\",50.0,,1.50 GiB\r\n";
  EXPECT_EQ(ToCsv(Tiny()), expected);
  WriteOptions lf;
  lf.crlf = false;
  EXPECT_EQ(ToCsv(Tiny(), lf).find('\r'), std::string::npos);
}

ResultTable WithReference() {
  ResultTable t;
  t.row_header = "Order";
  t.columns = {{"R@1", "", Align::kRight, NumberFormat::Percent(1), Better::kHigher},
               {"N_db", "", Align::kRight, NumberFormat::Integer(), Better::kNone}};
  Cell r1 = Cell::Of(0.7241);
  r1.reference = 0.731;
  Cell n = Cell::Of(91834);
  n.reference = 92000;
  n.reference_text = "92K";
  t.rows.push_back({"3", "", {r1, n}});
  t.rows.push_back({"0", "", {Cell::Of(0.5), Cell::Of(100)}});  // no paper value
  return t;
}

TEST(Writers, ReferenceInline) {
  const std::string expected =
      "| Order |                     R@1 |                    N_db |\n"
      "| :---- | ----------------------: | ----------------------: |\n"
      "| 3     | 72.4 (paper 73.1, -0.7) | 91834 (paper 92K, -166) |\n"
      "| 0     |                    50.0 |                     100 |\n";
  EXPECT_EQ(ToMarkdown(WithReference()), expected);
  WriteOptions nodelta;
  nodelta.delta = false;
  EXPECT_NE(ToMarkdown(WithReference(), nodelta).find("72.4 (paper 73.1) |"), std::string::npos);
  WriteOptions none;
  none.reference = ReferenceStyle::kNone;
  EXPECT_EQ(ToMarkdown(WithReference(), none).find("paper"), std::string::npos);
}

TEST(Writers, ReferenceColumns) {
  WriteOptions o;
  o.reference = ReferenceStyle::kColumns;
  const std::string tex = ToLatex(WithReference(), o);
  EXPECT_NE(tex.find("\\begin{tabular}{lrrrrrr}"), std::string::npos) << tex;
  EXPECT_NE(tex.find("Order & R@1 & R@1 paper & R@1 $\\Delta$ & N\\_db & N\\_db paper & N\\_db $\\Delta$ \\\\"),
            std::string::npos)
      << tex;
  EXPECT_NE(tex.find("3 & 72.4 & 73.1 & -0.7 & 91834 & 92K & -166 \\\\"), std::string::npos) << tex;
  EXPECT_NE(tex.find("0 & 50.0 & -- & -- & 100 & -- & -- \\\\"), std::string::npos) << tex;
  // CSV writes references as columns even when inline is asked for.
  const std::string csv = ToCsv(WithReference());
  EXPECT_EQ(csv,
            "Order,R@1,R@1 paper,R@1 \xce\x94,N_db,N_db paper,N_db \xce\x94\r\n"
            "3,72.4,73.1,-0.7,91834,92K,-166\r\n"
            "0,50.0,,,100,,\r\n");
}

TEST(Writers, BoldBestMarkdown) {
  WriteOptions o;
  o.bold_best = true;
  const std::string md = ToMarkdown(Tiny(), o);
  EXPECT_NE(md.find("|  **72.4** |"), std::string::npos) << md;
  EXPECT_NE(md.find("| **67.00 KiB** |"), std::string::npos) << md;  // lower storage is better
  EXPECT_NE(md.find("|      50.0 |"), std::string::npos) << md;
}

TEST(Writers, RenderAndChecks) {
  EXPECT_EQ(Render(Tiny(), "markdown"), ToMarkdown(Tiny()));
  EXPECT_EQ(Render(Tiny(), "latex"), ToLatex(Tiny()));
  EXPECT_EQ(FormatExtension("CSV"), "csv");
  EXPECT_THROW_WITH(Render(Tiny(), "html"), "'html'", "md, tex, csv");
  ResultTable bad = Tiny();
  bad.rows[1].cells.pop_back();
  EXPECT_THROW_WITH(ToMarkdown(bad), "row 1", "2 cells", "(3)");
}

}  // namespace
}  // namespace vpr::report
