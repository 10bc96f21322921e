// actiond-view: pictures of what the pipeline computes, like the thesis figures.
//
//   actiond-view flow --input URI --out DIR --masks [--frames A:B] [--leaf M] [--grid 4x4x2]
//                     [--arrow-scale S] [--every K] [--vmax V] [--no-rejection] [--reference R]
//                     [--depth-band M]
//
// flow: for each frame, the colour image (dimmed) with each person's points coloured by flow
// norm (blue = still .. red = vmax m/s), the flow arrows from each point to its thesis "final
// point" (p + v dt, lengthened by --arrow-scale so that they are visible), and the descriptor
// grid of thesis figures 6.1-6.3: the person's bounding box, z up, cut into NX x NY x NZ cells,
// projected to the image. Written as DIR/flow_NNNNNN.png.
//
// --depth-band M keeps only masked pixels within M metres of the mask's median depth (0 = all).
// Inputs: seq:DIR (colour N.jpg, depth N_depth.png in mm, mask N_mask.jpg, intrinsics from
// N_camera.xml; `seq:DIR?fps=F` sets the frame rate, default 30) and FILE.rgbd (people from the
// recorded truth.instance masks). --masks takes the person from these masks (unprojected here,
// camera "image up" as z up); without --masks the person would come from perception
// (CloudBuilder + PeopleDetector + Tracker), which this tool does not wire yet.
#include "actiond/core/error.hpp"
#include "actiond/flow/masked_cloud.hpp"
#include "actiond/flow/person_flow.hpp"
#include "actiond/io/image_file.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "actiond/io/source_uri.hpp"
#include "common/cli.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
// GCC 12 at -O1 reports a false maybe-uninitialized inside std::regex's std::function.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace actiond;

namespace {

// ---- a small rasteriser: alpha-blended thick lines, arrows, dots --------------------------------
struct Canvas {
  io::Image8 img;
  void blend(int x, int y, const uint8_t c[3], float a) {
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
    uint8_t* p = &img.data[(size_t(y) * img.width + x) * 3];
    for (int k = 0; k < 3; ++k) p[k] = uint8_t(std::lround(p[k] * (1 - a) + c[k] * a));
  }
  void dot(float x, float y, int radius, const uint8_t c[3], float a = 1.f) {
    const int cx = int(std::lround(x)), cy = int(std::lround(y));
    for (int dy = -radius; dy <= radius; ++dy)
      for (int dx = -radius; dx <= radius; ++dx)
        if (dx * dx + dy * dy <= radius * radius + radius) blend(cx + dx, cy + dy, c, a);
  }
  void line(Eigen::Vector2f p, Eigen::Vector2f q, const uint8_t c[3], float a = 1.f, int width = 1) {
    const float len = (q - p).norm();
    const int steps = std::max(1, int(std::ceil(len)));
    if (!std::isfinite(len) || len > 4 * (img.width + img.height)) return;
    for (int s = 0; s <= steps; ++s) {
      const Eigen::Vector2f r = p + (q - p) * (float(s) / float(steps));
      if (width <= 1)
        blend(int(std::lround(r.x())), int(std::lround(r.y())), c, a);
      else
        dot(r.x(), r.y(), width / 2, c, a);
    }
  }
  void arrow(Eigen::Vector2f p, Eigen::Vector2f q, const uint8_t c[3]) {
    line(p, q, c, 1.f, 2);
    const Eigen::Vector2f d = q - p;
    const float len = d.norm();
    if (len < 3) return;
    const Eigen::Vector2f u = d / len, n(-u.y(), u.x());
    const float h = std::min(6.f, 0.35f * len);
    line(q, q - h * u + 0.6f * h * n, c, 1.f, 2);
    line(q, q - h * u - 0.6f * h * n, c, 1.f, 2);
  }
};

// Blue (0) -> cyan -> green -> yellow -> red (>= 1).
void colormap(float t, uint8_t out[3]) {
  t = std::clamp(t, 0.f, 1.f);
  const float r = std::clamp(1.5f - std::abs(4 * t - 3), 0.f, 1.f), g = std::clamp(1.5f - std::abs(4 * t - 2), 0.f, 1.f),
              b = std::clamp(1.5f - std::abs(4 * t - 1), 0.f, 1.f);
  out[0] = uint8_t(255 * r), out[1] = uint8_t(255 * g), out[2] = uint8_t(255 * b);
}

// ---- inputs -------------------------------------------------------------------------------
struct Input {
  CameraIntrinsics intrinsics;
  std::function<bool(Frame&)> next;  // false at the end
};

CameraIntrinsics read_opencv_intrinsics(const fs::path& xml, CameraIntrinsics k) {
  std::ifstream in(xml);
  if (!in) return k;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  std::smatch m;
  if (std::regex_search(s, m, std::regex("<intrinsic[^>]*>[\\s\\S]*?<data>([^<]*)</data>"))) {
    std::istringstream d(m[1].str());
    double v[9];
    for (double& x : v) d >> x;
    if (d) k.fx = v[0], k.cx = v[2], k.fy = v[4], k.cy = v[5];
  }
  return k;
}

Input open_seq(const io::SourceUri& uri) {
  struct Item {
    uint64_t n;
    fs::path color, depth, mask;
  };
  auto items = std::make_shared<std::vector<Item>>();
  const fs::path dir = uri.target;
  if (!fs::is_directory(dir)) throw InputError("seq:" + uri.target + ": not a folder");
  const std::regex depth_name("([0-9]+)_depth\\.png");
  for (const auto& e : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (!std::regex_match(name, m, depth_name)) continue;
    Item it{std::stoull(m[1].str()), {}, e.path(), {}};
    for (const char* ext : {".jpg", ".png"})
      if (fs::exists(dir / (m[1].str() + ext))) it.color = dir / (m[1].str() + ext);
    for (const char* ext : {"_mask.jpg", "_mask.png"})
      if (fs::exists(dir / (m[1].str() + ext))) it.mask = dir / (m[1].str() + ext);
    items->push_back(it);
  }
  if (items->empty()) throw InputError("seq:" + uri.target + ": no N_depth.png files");
  std::sort(items->begin(), items->end(), [](const Item& a, const Item& b) { return a.n < b.n; });
  const double fps = uri.options.count("fps") ? std::stod(uri.options.at("fps")) : 30.0;
  Input in;
  char first[32];
  std::snprintf(first, sizeof first, "%010llu_camera.xml", (unsigned long long)(*items)[0].n);
  in.intrinsics = read_opencv_intrinsics(dir / first, CameraIntrinsics{640, 480, 525, 525, 319.5, 239.5});
  auto pos = std::make_shared<size_t>(0);
  in.next = [items, pos, fps](Frame& f) {
    if (*pos >= items->size()) return false;
    const Item& it = (*items)[(*pos)++];
    const io::Image16 d = io::read_png16(it.depth.string());
    f.depth.width = d.width, f.depth.height = d.height, f.depth.unit_m = 0.001f, f.depth.data = d.data;
    f.color = {};
    if (!it.color.empty()) {
      const io::Image8 c = io::read_image8(it.color.string(), 3);
      f.color.width = c.width, f.color.height = c.height, f.color.data = c.data;
    }
    f.truth = {};
    if (!it.mask.empty()) {
      const io::Image8 m = io::read_image8(it.mask.string(), 1);
      f.truth.instance.resize(m.data.size());
      for (size_t i = 0; i < m.data.size(); ++i) f.truth.instance[i] = m.data[i] >= 128;
      f.truth.people.push_back(PersonTruth{1, "", {}});
    }
    f.index = it.n;
    f.timestamp_ns = int64_t(double(it.n) / fps * 1e9);
    return true;
  };
  return in;
}

Input open_rgbd(const std::string& path) {
  auto reader = std::make_shared<io::RgbdReader>(path);
  Input in;
  in.intrinsics = reader->header().intrinsics;
  in.next = [reader](Frame& f) { return reader->next(f); };
  return in;
}

// The options of `actiond-view flow`, filled by the command line.
struct FlowViewArgs {
  std::string input, out_dir, reference = "absolute", frames, grid = "4x4x2";
  bool masks = false, no_rejection = false;
  float leaf = 0.02f, arrow_scale = 3.f, vmax = 1.0f, depth_band = 0.4f;
  int every = 2;
};

void add_flow_options(CLI::App& sub, FlowViewArgs& o) {
  sub.add_option("--input", o.input, "seq:DIR or FILE.rgbd")->required();
  sub.add_option("--out", o.out_dir, "folder for the flow_NNNNNN.png pictures")->required();
  sub.add_flag("--masks", o.masks, "take the person from the recorded masks (required for now)");
  sub.add_option("--frames", o.frames, "A:B, the frames to draw (default: all)");
  sub.add_option("--leaf", o.leaf, "voxel leaf, metres")->check(tools::at_least(0.001f));
  sub.add_option("--arrow-scale", o.arrow_scale, "arrow lengthening")->check(tools::at_least(0.f));
  sub.add_option("--every", o.every, "draw every K-th frame")->check(tools::at_least(1));
  sub.add_option("--vmax", o.vmax, "flow norm shown red, m/s")->check(tools::at_least(0.001f));
  sub.add_flag("--no-rejection", o.no_rejection, "keep every correspondence");
  sub.add_option("--depth-band", o.depth_band, "keep masked pixels within M metres of the median depth (0 = all)")
      ->check(tools::at_least(0.f));
  sub.add_option("--reference", o.reference, "flow reference")->check(CLI::IsMember({"absolute", "centroid", "median"}));
  sub.add_option("--grid", o.grid, "descriptor grid NXxNYxNZ");
}

int view_flow(const FlowViewArgs& o) {
  const std::string &input = o.input, &out_dir = o.out_dir, &reference = o.reference;
  const bool masks = o.masks, rejection = !o.no_rejection;
  const float leaf = o.leaf, arrow_scale = o.arrow_scale, vmax = o.vmax, depth_band = o.depth_band;
  const int every = o.every;
  long first = 0, last = -1;
  if (!o.frames.empty()) {
    const auto c = o.frames.find(':');
    if (c == std::string::npos || !CLI::detail::lexical_cast(o.frames.substr(0, c), first) ||
        !CLI::detail::lexical_cast(o.frames.substr(c + 1), last))
      throw InputError("--frames: expected A:B, got " + o.frames);
  }
  int gx = 0, gy = 0, gz = 0;
  char tail = 0;
  if (std::sscanf(o.grid.c_str(), "%dx%dx%d%c", &gx, &gy, &gz, &tail) != 3 || gx < 1 || gy < 1 || gz < 1)
    throw InputError("--grid: expected NXxNYxNZ, e.g. 4x4x2, got " + o.grid);
  if (input.empty() || out_dir.empty()) throw InputError("--input and --out are required");
  if (!masks)
    throw InputError("without --masks the person comes from perception, which actiond-view does not wire yet: use --masks");
  const io::SourceUri uri = io::parse_source_uri(input);
  Input in = uri.scheme == "seq" ? open_seq(uri) : uri.scheme == "rgbd" ? open_rgbd(uri.target)
                                                 : throw InputError(input + ": actiond-view reads seq:DIR and FILE.rgbd");
  fs::create_directories(out_dir);
  flow::FlowParams params;
  params.rejection.enabled = rejection;
  params.reference = reference;
  std::map<uint32_t, std::unique_ptr<flow::PersonFlow>> flows;
  flow::MaskedCloudBuilder builder;
  PointCloud cloud;
  std::vector<uint8_t> mask;
  Frame f;
  long index = -1, written = 0;
  const CameraIntrinsics& k = in.intrinsics;
  const auto project = [&](const Eigen::Vector3f& up) { return k.project(flow::up_to_camera(up)); };
  while (in.next(f)) {
    ++index;
    if (last >= 0 && index > last) break;
    const size_t npix = size_t(f.depth.width) * f.depth.height;
    // Flow needs the frame before the first one drawn.
    const bool draw = index >= first;
    if (index + 1 < first) continue;
    Canvas cv;
    cv.img.width = f.depth.width, cv.img.height = f.depth.height, cv.img.channels = 3;
    cv.img.data.assign(npix * 3, 60);
    if (!f.color.empty())
      for (size_t i = 0; i < npix * 3; ++i) cv.img.data[i] = uint8_t(f.color.data[i] * 0.55f);
    if (f.truth.instance.size() == npix)
      for (const auto& person : f.truth.people) {
        mask.assign(npix, 0);
        for (size_t p = 0; p < npix; ++p) mask[p] = f.truth.instance[p] == person.id && f.depth.data[p];
        if (depth_band > 0) {  // a real mask's edge pixels fall on the wall behind the person
          std::vector<uint16_t> z;
          for (size_t p = 0; p < npix; ++p)
            if (mask[p]) z.push_back(f.depth.data[p]);
          if (z.empty()) continue;
          std::nth_element(z.begin(), z.begin() + long(z.size() / 2), z.end());
          const float zm = z[z.size() / 2] * f.depth.unit_m;
          for (size_t p = 0; p < npix; ++p)
            if (mask[p] && std::abs(f.depth.data[p] * f.depth.unit_m - zm) > depth_band) mask[p] = 0;
        }
        builder.build(f.depth, f.color, k, mask.data(), leaf, cloud);
        if (cloud.size() < 20) continue;
        flow::camera_to_up_frame(cloud);
        auto& pf = flows[person.id];
        if (!pf) pf = std::make_unique<flow::PersonFlow>(params);
        const flow::FlowStats st = pf->compute(cloud, f.seconds());
        if (!draw) continue;
        const flow::FlowCloud& fl = pf->flow();
        // The descriptor grid around the person (thesis 6.1.1: the cloud centred in the grid).
        Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
        for (size_t i = 0; i < fl.size(); ++i) lo = lo.cwiseMin(fl.points.point(i)), hi = hi.cwiseMax(fl.points.point(i));
        const uint8_t grid_col[3] = {255, 255, 255};
        const int n[3] = {gx, gy, gz};
        for (int axis = 0; axis < 3; ++axis) {
          const int u = (axis + 1) % 3, v = (axis + 2) % 3;
          for (int i = 0; i <= n[u]; ++i)
            for (int j = 0; j <= n[v]; ++j) {
              Eigen::Vector3f p0, p1;
              p0[u] = p1[u] = lo[u] + (hi[u] - lo[u]) * float(i) / float(n[u]);
              p0[v] = p1[v] = lo[v] + (hi[v] - lo[v]) * float(j) / float(n[v]);
              p0[axis] = lo[axis], p1[axis] = hi[axis];
              const bool edge = (i == 0 || i == n[u]) && (j == 0 || j == n[v]);
              cv.line(project(p0), project(p1), grid_col, edge ? 0.8f : 0.35f, 1);
            }
        }
        // Points coloured by norm (undefined: grey), then the arrows on top.
        for (size_t i = 0; i < fl.size(); ++i) {
          uint8_t c[3] = {150, 150, 150};
          if (fl.defined[i]) colormap(fl.norm[i] / vmax, c);
          cv.dot(project(fl.points.point(i)).x(), project(fl.points.point(i)).y(), leaf >= 0.02f ? 2 : 1, c,
                 fl.defined[i] ? 1.f : 0.5f);
        }
        size_t drawn = 0;
        for (size_t i = 0; i < fl.size(); ++i) {
          if (!fl.defined[i] || (drawn++ % size_t(every))) continue;
          uint8_t c[3];
          colormap(fl.norm[i] / vmax, c);
          const Eigen::Vector3f p = fl.points.point(i), q = p + arrow_scale * fl.dt * fl.velocity(i);
          cv.arrow(project(p), project(q), c);
        }
        std::printf("frame %ld person %u: %zu points, %zu matched, %zu kept\n", index, person.id, st.points, st.matched,
                    st.kept());
      }
    if (!draw) continue;
    char name[64];
    std::snprintf(name, sizeof name, "flow_%06ld.png", index);
    io::write_png((fs::path(out_dir) / name).string(), cv.img);
    ++written;
  }
  std::printf("wrote %ld pictures to %s\n", written, out_dir.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Pictures of what the pipeline computes, like the thesis figures.", "actiond-view"};
  app.require_subcommand(1);
  FlowViewArgs flow_args;
  CLI::App* flow = app.add_subcommand("flow", "each person's flow, its arrows and the descriptor grid, per frame");
  add_flow_options(*flow, flow_args);
  if (auto code = actiond::tools::parse_args(app, argc, argv)) return *code;
  try {
    return view_flow(flow_args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-view: %s\n", e.what());
    return 1;
  }
}
