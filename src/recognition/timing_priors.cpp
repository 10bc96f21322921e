#include "actiond/recognition/timing_priors.hpp"

#include "actiond/core/error.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>

namespace actiond::recognition {

TimingPriors TimingPriors::fallback(int classes) {
  TimingPriors p;
  const size_t n = size_t(std::max(classes, 0));
  p.short_frames.assign(n, kFallbackShort);
  p.mean_frames.assign(n, kFallbackMean);
  p.next.assign(n, std::vector<double>(n, n > 1 ? 1.0 / double(n - 1) : 0.0));
  for (size_t a = 0; a < n; ++a) p.next[a][a] = 0;
  return p;
}

TimingPriors TimingPriors::learn(const std::vector<const std::vector<int>*>& tracks, int classes, int transition,
                                 int transition_frames) {
  TimingPriors p = fallback(classes);
  const size_t n = p.short_frames.size();
  std::vector<std::vector<double>> lengths(n);
  std::vector<std::vector<double>> follows(n, std::vector<double>(n, 0.0));
  for (const std::vector<int>* labels : tracks) {
    // Runs of one label; unknown frames (-1) inside a run count to it, between two labels to neither.
    int run = -1, prev_run = -1;
    double len = 0;
    // A track's first and last runs are cut by the track's birth and end: their lengths are not
    // durations (they still say which action follows which).
    bool first = true;
    for (size_t i = 0; i <= labels->size(); ++i) {
      const int l = i < labels->size() ? (*labels)[i] : -2;  // -2: the end
      if (l == -1) continue;
      if (l == run) {
        ++len;
        continue;
      }
      if (run >= 0 && run < int(n)) {
        if (!first && l != -2) lengths[size_t(run)].push_back(len);
        if (prev_run >= 0 && prev_run != run) follows[size_t(prev_run)][size_t(run)] += 1;
        prev_run = run;
      }
      if (run != -1) first = false;  // any run before (also of a label below -1: a boundary) ends the cut one
      run = l, len = 1;
    }
  }
  for (size_t c = 0; c < n; ++c) {
    auto& v = lengths[c];
    if (v.empty()) continue;
    std::sort(v.begin(), v.end());
    double sum = 0;
    for (double x : v) sum += x;
    p.mean_frames[c] = sum / double(v.size());
    p.short_frames[c] = v[size_t(0.1 * double(v.size() - 1))];
    p.learned = true;
  }
  // Next-segment probabilities with one pseudo-count per pair (a pair never seen stays possible).
  for (size_t a = 0; a < n; ++a) {
    double total = 0;
    for (size_t b = 0; b < n; ++b) {
      if (a == b || int(b) == transition || int(a) == transition) continue;
      follows[a][b] += 1, total += follows[a][b];
    }
    for (size_t b = 0; b < n; ++b) p.next[a][b] = total > 0 && follows[a][b] > 0 ? follows[a][b] / total : 0;
  }
  if (transition >= 0 && transition < int(n)) {
    // Between two actions the classifier says "transition" for about a window's length: half of
    // the changes go through it (our guess; the truth has no such class), and after it any action
    // as often as actions start in the truth.
    const size_t x = size_t(transition);
    std::vector<double> starts(n, 0.0);
    double total = 0;
    for (size_t c = 0; c < n; ++c)
      if (c != x) starts[c] = double(lengths[c].size()) + 1, total += starts[c];
    for (size_t c = 0; c < n; ++c) p.next[x][c] = c == x ? 0 : starts[c] / total;
    for (size_t a = 0; a < n; ++a) {
      if (a == x) continue;
      for (size_t b = 0; b < n; ++b) p.next[a][b] *= 0.5;
      p.next[a][x] = 0.5;
    }
    p.short_frames[x] = 1, p.mean_frames[x] = std::max(1, transition_frames);
  }
  return p;
}

nlohmann::json TimingPriors::json() const {
  return {{"short_frames", short_frames}, {"mean_frames", mean_frames}, {"next", next}, {"learned", learned}};
}

TimingPriors TimingPriors::from_json(const nlohmann::json& j, int classes) {
  TimingPriors p;
  try {
    p.short_frames = j.at("short_frames").get<std::vector<double>>();
    p.mean_frames = j.at("mean_frames").get<std::vector<double>>();
    p.next = j.at("next").get<std::vector<std::vector<double>>>();
    p.learned = j.value("learned", true);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("model file: timing: ") + e.what());
  }
  const size_t n = size_t(classes);
  bool ok = p.short_frames.size() == n && p.mean_frames.size() == n && p.next.size() == n;
  for (const auto& row : p.next) ok = ok && row.size() == n;
  for (size_t c = 0; ok && c < n; ++c) ok = p.short_frames[c] >= 1 && p.mean_frames[c] >= 1;
  if (!ok) throw InputError("model file: timing: expected " + std::to_string(n) + " classes' lengths (>= 1 frame) and a " +
                            std::to_string(n) + " x " + std::to_string(n) + " next matrix");
  return p;
}

}  // namespace actiond::recognition
