#include "actiond/recognition/confusion_matrix.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace actiond::recognition {

ConfusionMatrix::ConfusionMatrix(std::vector<std::string> names) : classes(std::move(names)) {
  counts.assign(classes.size(), std::vector<int>(classes.size(), 0));
}

void ConfusionMatrix::add(int truth, int predicted) {
  if (truth < 0 || truth >= int(classes.size()) || predicted < 0 || predicted >= int(classes.size())) return;
  counts[size_t(truth)][size_t(predicted)]++;
}

int ConfusionMatrix::total() const {
  int n = 0;
  for (const auto& r : counts)
    for (int v : r) n += v;
  return n;
}

double ConfusionMatrix::accuracy() const {
  int ok = 0, n = total();
  for (size_t i = 0; i < counts.size(); ++i) ok += counts[i][i];
  return n ? double(ok) / n : 0.0;
}

double ConfusionMatrix::precision(int c) const {
  int col = 0;
  for (const auto& r : counts) col += r[size_t(c)];
  return col ? double(counts[size_t(c)][size_t(c)]) / col : 0.0;
}

double ConfusionMatrix::recall(int c) const {
  int row = 0;
  for (int v : counts[size_t(c)]) row += v;
  return row ? double(counts[size_t(c)][size_t(c)]) / row : 0.0;
}

double ConfusionMatrix::mean_precision() const {
  double s = 0;
  for (int c = 0; c < int(classes.size()); ++c) s += precision(c);
  return classes.empty() ? 0 : s / double(classes.size());
}

double ConfusionMatrix::mean_recall() const {
  double s = 0;
  for (int c = 0; c < int(classes.size()); ++c) s += recall(c);
  return classes.empty() ? 0 : s / double(classes.size());
}

namespace {
std::string abbrev(const std::string& s, size_t n) { return s.size() <= n ? s : s.substr(0, n); }
}  // namespace

std::string ConfusionMatrix::text() const {
  std::ostringstream o;
  char buf[64];
  o << "truth \\ predicted (fraction of each true class)\n" << std::string(14, ' ');
  for (const auto& c : classes) std::snprintf(buf, sizeof buf, "%6s", abbrev(c, 5).c_str()), o << buf;
  o << "  recall\n";
  for (size_t i = 0; i < classes.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%-14s", abbrev(classes[i], 13).c_str());
    o << buf;
    int row = 0;
    for (int v : counts[i]) row += v;
    for (size_t j = 0; j < classes.size(); ++j) {
      if (counts[i][j] == 0)
        std::snprintf(buf, sizeof buf, "%6s", ".");
      else
        std::snprintf(buf, sizeof buf, "%6.2f", double(counts[i][j]) / std::max(1, row));
      o << buf;
    }
    std::snprintf(buf, sizeof buf, "  %5.2f\n", recall(int(i)));
    o << buf;
  }
  o << std::string(14, ' ');
  for (size_t j = 0; j < classes.size(); ++j) std::snprintf(buf, sizeof buf, "%6.2f", precision(int(j))), o << buf;
  o << "  <- precision\n";
  std::snprintf(buf, sizeof buf, "accuracy %.3f  mean precision %.3f  (%d samples)\n", accuracy(), mean_precision(), total());
  o << buf;
  return o.str();
}

void ConfusionMatrix::to_json(nlohmann::json& j) const {
  j["classes"] = classes;
  j["counts"] = counts;
  j["accuracy"] = accuracy();
  j["mean_precision"] = mean_precision();
  j["mean_recall"] = mean_recall();
  j["samples"] = total();
  nlohmann::json per = nlohmann::json::object();
  for (int c = 0; c < int(classes.size()); ++c) per[classes[size_t(c)]] = {{"precision", precision(c)}, {"recall", recall(c)}};
  j["per_class"] = per;
}

std::string ConfusionMatrix::svg(const std::string& title) const {
  const int n = int(classes.size()), cell = n > 12 ? 26 : 44, left = 130, top = 120;
  const int w = left + n * cell + 90, h = top + n * cell + 60;
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
    << "\" font-family=\"sans-serif\" font-size=\"" << (n > 12 ? 9 : 12) << "\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  auto esc = [](std::string s) {
    std::string r;
    for (char c : s) r += c == '<' ? std::string("&lt;") : c == '&' ? std::string("&amp;") : std::string(1, c);
    return r;
  };
  char buf[256];
  std::snprintf(buf, sizeof buf, " — accuracy %.1f %%, mean precision %.1f %%", 100 * accuracy(), 100 * mean_precision());
  o << "<text x=\"10\" y=\"20\" font-size=\"14\" font-weight=\"bold\">" << esc(title) << esc(buf) << "</text>\n";
  o << "<text x=\"" << left << "\" y=\"" << top - 95 << "\">predicted →</text>\n";
  o << "<text x=\"10\" y=\"" << top - 8 << "\">true ↓</text>\n";
  for (int i = 0; i < n; ++i) {
    int row = 0;
    for (int v : counts[size_t(i)]) row += v;
    o << "<text x=\"" << left - 6 << "\" y=\"" << top + i * cell + cell / 2 + 4 << "\" text-anchor=\"end\">"
      << esc(classes[size_t(i)]) << "</text>\n";
    o << "<text transform=\"translate(" << left + i * cell + cell / 2 + 4 << "," << top - 6
      << ") rotate(-60)\">" << esc(classes[size_t(i)]) << "</text>\n";
    for (int j = 0; j < n; ++j) {
      double f = row ? double(counts[size_t(i)][size_t(j)]) / row : 0.0;
      int shade = int(255 - 200 * f);
      const char* hue = i == j ? "%d,%d,255" : "255,%d,%d";
      char col[32];
      std::snprintf(col, sizeof col, hue, shade, shade);
      o << "<rect x=\"" << left + j * cell << "\" y=\"" << top + i * cell << "\" width=\"" << cell << "\" height=\""
        << cell << "\" fill=\"rgb(" << col << ")\" stroke=\"#ccc\"/>\n";
      if (counts[size_t(i)][size_t(j)]) {
        std::snprintf(buf, sizeof buf, "%.2f", f);
        o << "<text x=\"" << left + j * cell + cell / 2 << "\" y=\"" << top + i * cell + cell / 2 + 4
          << "\" text-anchor=\"middle\" fill=\"" << (f > 0.6 ? "white" : "black") << "\">" << buf << "</text>\n";
      }
    }
    std::snprintf(buf, sizeof buf, "%.2f", recall(i));
    o << "<text x=\"" << left + n * cell + 8 << "\" y=\"" << top + i * cell + cell / 2 + 4 << "\">" << buf << "</text>\n";
  }
  o << "<text x=\"" << left + n * cell + 8 << "\" y=\"" << top - 8 << "\">recall</text>\n";
  o << "</svg>\n";
  return o.str();
}

}  // namespace actiond::recognition
