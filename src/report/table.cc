#include "report/table.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "util/error.h"
#include "util/strings.h"

namespace vpr::report {

namespace {

struct ByteUnit {
  const char* name;
  double size;
};
constexpr ByteUnit kByteUnits[] = {
    {"B", 1.0},           {"KiB", 1024.0},   {"MiB", 1048576.0}, {"GiB", 1073741824.0}, {"TiB", 1099511627776.0},
    {"KB", 1e3},          {"MB", 1e6},       {"GB", 1e9},        {"TB", 1e12}};

const ByteUnit* FindByteUnit(std::string_view name) {
  for (const auto& u : kByteUnits)
    if (name == u.name) return &u;
  return nullptr;
}

// Fixed-point text without a "-" on values that round to zero (fmt prints -0.0 for -0.04).
std::string Fixed(double v, int decimals) {
  std::string s = fmt::format("{:.{}f}", v, decimals);
  if (!s.empty() && s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string HumanBytes(double bytes, int decimals) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  double v = std::fabs(bytes);
  int u = 0;
  while (v >= 1024.0 && u < 4) {
    v /= 1024.0;
    ++u;
  }
  return fmt::format("{} {}", Fixed(bytes < 0 ? -v : v, u == 0 ? 0 : decimals), units[u]);
}

}  // namespace

// ---- NumberFormat ----

NumberFormat NumberFormat::Parse(std::string_view spec) {
  const std::string s = Trim(spec);
  size_t digits = s.size();
  while (digits > 0 && s[digits - 1] >= '0' && s[digits - 1] <= '9') --digits;
  const std::string name = s.substr(0, digits);
  std::optional<int> dec;
  if (digits < s.size()) dec = static_cast<int>(ParseInt(s.substr(digits), "number format decimals"));
  NumberFormat f;
  const std::string lname = ToLower(name);
  if (lname == "pct" || lname == "percent") {
    f = Percent(dec.value_or(1));
  } else if (lname == "f" || lname == "fixed" || lname == "num" || lname == "number") {
    f = Number(dec.value_or(3));
  } else if (lname == "int" || lname == "integer") {
    f = Integer();
  } else if (lname == "text") {
    f = Text();
  } else if (lname == "bytes" || lname == "human") {
    f = Bytes("auto", dec.value_or(2));
  } else if (lname == "raw") {
    f = Bytes("B", 0);
  } else if (const ByteUnit* u = FindByteUnit(name)) {
    f = Bytes(u->name, std::string_view(u->name) == "B" ? 0 : dec.value_or(2));
  } else if (lname == "ms") {
    f = Duration("ms", dec.value_or(1));
  } else if (lname == "s" || lname == "sec") {
    f = Duration("s", dec.value_or(3));
  } else {
    ThrowConfig("number format '{}': unknown name '{}' (expected pct, f, int, text, bytes, raw, B, KiB, MiB, GiB, "
                "TiB, KB, MB, GB, TB, ms or s, optionally followed by the number of decimals, e.g. pct2, GiB3, ms0)",
                s, name);
  }
  if (dec && (f.kind == Kind::kInteger || f.kind == Kind::kText || f.unit == "B") && *dec != 0)
    ThrowConfig("number format '{}': '{}' takes no decimals", s, name);
  f.Check();
  return f;
}

std::string NumberFormat::Name() const {
  switch (kind) {
    case Kind::kText: return "text";
    case Kind::kInteger: return "int";
    case Kind::kNumber: return fmt::format("f{}", decimals);
    case Kind::kPercent: return fmt::format("pct{}", decimals);
    case Kind::kBytes:
      if (unit == "auto") return fmt::format("bytes{}", decimals);
      if (unit == "B") return "raw";
      return fmt::format("{}{}", unit, decimals);
    case Kind::kDuration: return fmt::format("{}{}", unit, decimals);
  }
  return "?";
}

void NumberFormat::Check() const {
  if (decimals < 0 || decimals > 12) ThrowConfig("number format {}: decimals {} outside 0..12", Name(), decimals);
  if (kind == Kind::kBytes && unit != "auto" && !FindByteUnit(unit))
    ThrowConfig("number format: byte unit '{}' is not one of auto, B, KiB, MiB, GiB, TiB, KB, MB, GB, TB", unit);
  if (kind == Kind::kDuration && unit != "ms" && unit != "s")
    ThrowConfig("number format: duration unit '{}' is not ms or s", unit);
}

double NumberFormat::Scale() const {
  switch (kind) {
    case Kind::kPercent: return 100.0;
    case Kind::kBytes: return unit == "auto" ? 1.0 : 1.0 / FindByteUnit(unit)->size;
    case Kind::kDuration: return unit == "ms" ? 1000.0 : 1.0;
    default: return 1.0;
  }
}

std::string NumberFormat::UnitLabel() const {
  switch (kind) {
    case Kind::kPercent: return "%";
    case Kind::kBytes: return unit == "auto" ? "" : unit;
    case Kind::kDuration: return unit;
    default: return "";
  }
}

std::string NumberFormat::Format(double v) const {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  switch (kind) {
    case Kind::kText: return fmt::format("{}", v);
    case Kind::kInteger: return Fixed(std::round(v), 0);
    case Kind::kNumber: return Fixed(v, decimals);
    case Kind::kPercent: return Fixed(100.0 * v, decimals);
    case Kind::kBytes:
      if (unit == "auto") return HumanBytes(v, decimals);
      return Fixed(v * Scale(), unit == "B" ? 0 : decimals);
    case Kind::kDuration: return Fixed(v * Scale(), decimals);
  }
  return "?";
}

std::string NumberFormat::FormatDelta(double d) const {
  std::string mag = Format(std::fabs(d));
  // Zero after rounding carries no sign.
  if (mag.find_first_of("123456789") == std::string::npos) return mag;
  return (d < 0 ? "-" : "+") + mag;
}

// ---- ResultTable ----

bool ResultTable::HasReference() const {
  for (const auto& r : rows)
    for (const auto& c : r.cells)
      if (c.reference || !c.reference_text.empty()) return true;
  return false;
}

void ResultTable::Check() const {
  for (const auto& c : columns) c.format.Check();
  for (size_t i = 0; i < rows.size(); ++i)
    if (rows[i].cells.size() != columns.size())
      Throw("table row {} ('{}') has {} cells, expected one per column ({})", i, rows[i].label, rows[i].cells.size(),
            columns.size());
}

// ---- escaping ----

std::string EscapeLatex(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 8);
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    switch (c) {
      case '\\': out += "\\textbackslash{}"; continue;
      case '{': out += "\\{"; continue;
      case '}': out += "\\}"; continue;
      case '$': out += "\\$"; continue;
      case '&': out += "\\&"; continue;
      case '%': out += "\\%"; continue;
      case '#': out += "\\#"; continue;
      case '_': out += "\\_"; continue;
      case '~': out += "\\textasciitilde{}"; continue;
      case '^': out += "\\textasciicircum{}"; continue;
      default: break;
    }
    // A few UTF-8 symbols the reports use, as math (pdfLaTeX has no glyph mapping for them by default).
    static constexpr std::pair<std::string_view, std::string_view> kSymbols[] = {
        {"\xce\x94", "$\\Delta$"}, {"\xc3\x97", "$\\times$"}, {"\xc2\xb1", "$\\pm$"}, {"\xc2\xb5", "$\\mu$"},
        {"\xcf\x88", "$\\psi$"}};
    bool replaced = false;
    for (const auto& [utf8, tex] : kSymbols) {
      if (s.substr(i, utf8.size()) == utf8) {
        out += tex;
        i += utf8.size() - 1;
        replaced = true;
        break;
      }
    }
    if (!replaced) out += c;
  }
  return out;
}

std::string CsvField(std::string_view s) {
  const bool quote = s.find_first_of(",\"\r\n") != std::string_view::npos ||
                     (!s.empty() && (s.front() == ' ' || s.back() == ' '));
  if (!quote) return std::string(s);
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

std::string EscapeMarkdownCell(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n' || c == '\r') out += ' ';
    else out += c;
  }
  return out;
}

// ---- layout shared by the writers ----

namespace {

struct GridColumn {
  std::string header, group;
  Align align = Align::kRight;
};
struct GridCell {
  std::string text;
  bool missing = false;
  bool bold = false;
  std::string suffix;  // inline reference " (paper 73.1, -0.7)", printed after the (possibly bold) number
};
struct Grid {
  std::string row_header;
  std::vector<GridColumn> columns;
  std::vector<const Row*> rows;
  std::vector<std::vector<GridCell>> cells;  // [row][grid column]
  bool has_groups = false;
};

bool ColumnHasReference(const ResultTable& t, size_t c) {
  for (const auto& r : t.rows)
    if (r.cells[c].reference || !r.cells[c].reference_text.empty()) return true;
  return false;
}

GridCell OursCell(const Cell& cell, const NumberFormat& f) {
  if (!cell.text.empty()) return {cell.text, false, false, ""};
  if (cell.value && f.kind != NumberFormat::Kind::kText) return {f.Format(*cell.value), false, false, ""};
  return {"", true, false, ""};
}

GridCell PaperCell(const Cell& cell, const NumberFormat& f) {
  if (!cell.reference_text.empty()) return {cell.reference_text, false, false, ""};
  if (cell.reference) return {f.Format(*cell.reference), false, false, ""};
  return {"", true, false, ""};
}

GridCell DeltaCell(const Cell& cell, const NumberFormat& f) {
  if (cell.value && cell.reference && f.kind != NumberFormat::Kind::kText)
    return {f.FormatDelta(*cell.value - *cell.reference), false, false, ""};
  return {"", true, false, ""};
}

// Which cells of column c print as the best: equal printed text to the best value.
std::vector<bool> BestOf(const ResultTable& t, size_t c) {
  std::vector<bool> best(t.rows.size(), false);
  const Column& col = t.columns[c];
  if (col.better == Better::kNone || col.format.kind == NumberFormat::Kind::kText) return best;
  std::optional<double> b;
  for (const auto& r : t.rows) {
    const auto& v = r.cells[c].value;
    if (!v || std::isnan(*v)) continue;
    if (!b || (col.better == Better::kHigher ? *v > *b : *v < *b)) b = *v;
  }
  if (!b) return best;
  const std::string bt = col.format.Format(*b);
  for (size_t i = 0; i < t.rows.size(); ++i)
    best[i] = t.rows[i].cells[c].value && col.format.Format(*t.rows[i].cells[c].value) == bt;
  return best;
}

Grid Layout(const ResultTable& t, const WriteOptions& o, bool csv) {
  t.Check();
  Grid g;
  g.row_header = t.row_header;
  for (const auto& r : t.rows) g.rows.push_back(&r);
  g.cells.resize(t.rows.size());
  ReferenceStyle style = o.reference;
  if (csv && style == ReferenceStyle::kInline) style = ReferenceStyle::kColumns;
  for (size_t c = 0; c < t.columns.size(); ++c) {
    const Column& col = t.columns[c];
    if (!col.group.empty()) g.has_groups = true;
    const bool ref = style != ReferenceStyle::kNone && ColumnHasReference(t, c);
    const std::vector<bool> best = o.bold_best ? BestOf(t, c) : std::vector<bool>(t.rows.size(), false);
    g.columns.push_back({col.header, col.group, col.align});
    const bool separate = ref && style == ReferenceStyle::kColumns;
    if (separate) {
      g.columns.push_back({col.header + " paper", col.group, col.align});
      if (o.delta) g.columns.push_back({col.header + " \xce\x94", col.group, col.align});
    }
    for (size_t i = 0; i < t.rows.size(); ++i) {
      const Cell& cell = t.rows[i].cells[c];
      GridCell ours = OursCell(cell, col.format);
      ours.bold = best[i] && !ours.missing;
      if (separate) {
        g.cells[i].push_back(ours);
        g.cells[i].push_back(PaperCell(cell, col.format));
        if (o.delta) g.cells[i].push_back(DeltaCell(cell, col.format));
        continue;
      }
      if (ref) {
        const GridCell paper = PaperCell(cell, col.format);
        if (!paper.missing) {
          // Inline: "72.4 (paper 73.1, -0.7)"; the bold mark (if any) stays on our number only.
          const GridCell delta = o.delta ? DeltaCell(cell, col.format) : GridCell{"", true, false, ""};
          std::string suffix = " (paper " + paper.text + (delta.missing ? "" : ", " + delta.text) + ")";
          if (ours.missing) ours.text = o.missing;
          ours.missing = false;
          ours.suffix = suffix;
        }
      }
      g.cells[i].push_back(ours);
    }
  }
  return g;
}

// The printed text of a grid cell in a writer: bold marking around our number, the inline suffix after.
std::string CellText(const GridCell& c, const std::string& missing, std::string (*esc)(std::string_view),
                     const char* bold_open, const char* bold_close) {
  if (c.missing) return missing;
  std::string out = c.bold ? bold_open + esc(c.text) + bold_close : esc(c.text);
  return out + esc(c.suffix);
}

// Display width in code points (UTF-8 continuation bytes do not count).
size_t Width(std::string_view s) {
  size_t n = 0;
  for (unsigned char c : s)
    if ((c & 0xC0) != 0x80) ++n;
  return n;
}

std::string Pad(const std::string& s, size_t width, Align a) {
  const size_t w = Width(s);
  if (w >= width) return s;
  const size_t fill = width - w;
  if (a == Align::kLeft) return s + std::string(fill, ' ');
  if (a == Align::kRight) return std::string(fill, ' ') + s;
  return std::string(fill / 2, ' ') + s + std::string(fill - fill / 2, ' ');
}

std::string CombinedHeader(const GridColumn& c) { return c.group.empty() ? c.header : c.group + " " + c.header; }

std::string Identity(std::string_view s) { return std::string(s); }

}  // namespace

std::string ToMarkdown(const ResultTable& t, const WriteOptions& o) {
  const Grid g = Layout(t, o, false);
  // GitHub tables have one header row: a spanning group is prefixed to each of its columns' headers.
  std::vector<std::vector<std::string>> lines;
  std::vector<Align> align = {Align::kLeft};
  std::vector<std::string> head = {EscapeMarkdownCell(g.row_header)};
  for (const auto& c : g.columns) {
    head.push_back(EscapeMarkdownCell(CombinedHeader(c)));
    align.push_back(c.align);
  }
  lines.push_back(head);
  for (size_t i = 0; i < g.rows.size(); ++i) {
    std::vector<std::string> line = {EscapeMarkdownCell(g.rows[i]->label)};
    for (const auto& c : g.cells[i]) line.push_back(CellText(c, o.missing, EscapeMarkdownCell, "**", "**"));
    lines.push_back(line);
  }
  std::vector<size_t> width(align.size(), 3);
  for (const auto& l : lines)
    for (size_t j = 0; j < l.size(); ++j) width[j] = std::max(width[j], Width(l[j]));
  std::string out;
  auto emit = [&](const std::vector<std::string>& l) {
    out += "|";
    for (size_t j = 0; j < l.size(); ++j) {
      out += ' ';
      out += Pad(l[j], width[j], align[j]);
      out += " |";
    }
    out += "\n";
  };
  emit(lines[0]);
  out += "|";
  for (size_t j = 0; j < align.size(); ++j) {
    std::string d(width[j], '-');
    if (align[j] == Align::kLeft || align[j] == Align::kCenter) d[0] = ':';
    if (align[j] == Align::kRight || align[j] == Align::kCenter) d.back() = ':';
    out += " " + d + " |";
  }
  out += "\n";
  for (size_t i = 1; i < lines.size(); ++i) emit(lines[i]);
  return out;
}

std::string EscapeHtml(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

std::string ToHtml(const ResultTable& t, const WriteOptions& o) {
  const Grid g = Layout(t, o, false);
  auto align = [](Align a) { return a == Align::kLeft ? "left" : a == Align::kCenter ? "center" : "right"; };
  std::string out = "<table class=\"results\">\n";
  if (!t.caption.empty()) out += "<caption>" + EscapeHtml(t.caption) + "</caption>\n";
  out += "<thead>\n";
  if (g.has_groups) {  // a spanning row for the column groups
    out += "<tr><th></th>";
    for (size_t j = 0; j < g.columns.size();) {
      size_t k = j;
      while (k < g.columns.size() && g.columns[k].group == g.columns[j].group) ++k;
      out += fmt::format("<th colspan=\"{}\">{}</th>", k - j, EscapeHtml(g.columns[j].group));
      j = k;
    }
    out += "</tr>\n";
  }
  out += "<tr><th style=\"text-align:left\">" + EscapeHtml(g.row_header) + "</th>";
  for (const auto& c : g.columns) out += fmt::format("<th style=\"text-align:{}\">{}</th>", align(c.align), EscapeHtml(c.header));
  out += "</tr>\n</thead>\n<tbody>\n";
  for (size_t i = 0; i < g.rows.size(); ++i) {
    const bool new_section = i > 0 && g.rows[i]->section != g.rows[i - 1]->section;
    out += new_section ? "<tr class=\"section\">" : "<tr>";
    out += "<th style=\"text-align:left\">" + EscapeHtml(g.rows[i]->label) + "</th>";
    for (size_t j = 0; j < g.cells[i].size(); ++j)
      out += fmt::format("<td style=\"text-align:{}\">{}</td>", align(g.columns[j].align),
                         CellText(g.cells[i][j], o.missing, EscapeHtml, "<b>", "</b>"));
    out += "</tr>\n";
  }
  return out + "</tbody>\n</table>\n";
}

std::string ToLatex(const ResultTable& t, const WriteOptions& o) {
  const Grid g = Layout(t, o, false);
  const std::string missing = o.missing == "-" ? "--" : EscapeLatex(o.missing);
  std::string spec = "l";
  for (const auto& c : g.columns) spec += c.align == Align::kLeft ? 'l' : (c.align == Align::kCenter ? 'c' : 'r');
  std::string out;
  const bool env = !t.caption.empty() || !t.label.empty();
  if (env) {
    out += "\\begin{table}[t]\n\\centering\n";
    if (!t.caption.empty()) out += "\\caption{" + EscapeLatex(t.caption) + "}\n";
    if (!t.label.empty()) out += "\\label{" + t.label + "}\n";
  }
  out += "\\begin{tabular}{" + spec + "}\n\\toprule\n";
  if (g.has_groups) {
    std::string line, rules;
    size_t j = 0;
    while (j < g.columns.size()) {
      size_t k = j;
      while (k + 1 < g.columns.size() && g.columns[k + 1].group == g.columns[j].group) ++k;
      const size_t span = k - j + 1;
      if (g.columns[j].group.empty()) {
        for (size_t s = 0; s < span; ++s) line += " &";
      } else {
        line += fmt::format(" & \\multicolumn{{{}}}{{c}}{{{}}}", span, EscapeLatex(g.columns[j].group));
        rules += fmt::format("\\cmidrule(lr){{{}-{}}}", j + 2, k + 2);
      }
      j = k + 1;
    }
    out += line.substr(1) + " \\\\\n";
    if (!rules.empty()) out += rules + "\n";
  }
  out += EscapeLatex(g.row_header);
  for (const auto& c : g.columns) out += " & " + EscapeLatex(c.header);
  out += " \\\\\n\\midrule\n";
  for (size_t i = 0; i < g.rows.size(); ++i) {
    if (i > 0 && g.rows[i]->section != g.rows[i - 1]->section) out += "\\midrule\n";
    out += EscapeLatex(g.rows[i]->label);
    for (const auto& c : g.cells[i]) out += " & " + CellText(c, missing, EscapeLatex, "\\textbf{", "}");
    out += " \\\\\n";
  }
  out += "\\bottomrule\n\\end{tabular}\n";
  if (env) out += "\\end{table}\n";
  return out;
}

std::string ToCsv(const ResultTable& t, const WriteOptions& o) {
  const Grid g = Layout(t, o, true);
  const char* eol = o.crlf ? "\r\n" : "\n";
  std::string out = CsvField(g.row_header);
  for (const auto& c : g.columns) {
    out += ',';
    out += CsvField(CombinedHeader(c));
  }
  out += eol;
  for (size_t i = 0; i < g.rows.size(); ++i) {
    out += CsvField(g.rows[i]->label);
    for (const auto& c : g.cells[i]) {
      out += ',';
      if (!c.missing) out += CsvField(CellText(c, "", Identity, "", ""));
    }
    out += eol;
  }
  return out;
}

std::string FormatExtension(std::string_view format) {
  const std::string f = ToLower(format);
  if (f == "md" || f == "markdown") return "md";
  if (f == "tex" || f == "latex") return "tex";
  if (f == "csv") return "csv";
  ThrowConfig("report format '{}' is not one of md, tex, csv", format);
}

std::string Render(const ResultTable& t, std::string_view format, const WriteOptions& o) {
  const std::string ext = FormatExtension(format);
  if (ext == "md") return ToMarkdown(t, o);
  if (ext == "tex") return ToLatex(t, o);
  return ToCsv(t, o);
}

}  // namespace vpr::report
