// The 3D flow on real Kinect data: a static desk (flow ~ 0) and a person turning about a vertical
// axis (one consistent rotation). Skips when ../shared/data is absent.
#include "actiond/core/error.hpp"
#include "actiond/flow/masked_cloud.hpp"
#include "actiond/flow/person_flow.hpp"
#include "actiond/flow/rigid_motion_fit.hpp"
#include "actiond/io/image_file.hpp"
#include "actiond/io/pcd_reader.hpp"
#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

using namespace actiond;
namespace fs = std::filesystem;

namespace {

float median_of(std::vector<float> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// An organised PCD cloud as a depth image + colour (0.1 mm units), so that the same masked-cloud
// voxel filter as for the image data applies (fx = fy = 525, cx = 319.5, cy = 239.5, README).
void pcd_to_images(const PointCloud& pc, DepthImage& depth, ColorImage& color) {
  depth.resize(pc.width, pc.height);
  depth.unit_m = 1e-4f;
  color.resize(pc.width, pc.height);
  for (int r = 0; r < pc.height; ++r)
    for (int c = 0; c < pc.width; ++c) {
      const size_t i = pc.index(r, c);
      if (!pc.valid(i) || pc.z[i] <= 0 || pc.z[i] > 6.5f) continue;
      depth.data[i] = uint16_t(std::lround(pc.z[i] / depth.unit_m));
      uint8_t* px = color.at(r, c);
      px[0] = pc.r[i], px[1] = pc.g[i], px[2] = pc.b[i];
    }
}

double pcd_time(const fs::path& p) {  // frame_20121214T142255.814212.pcd -> seconds of the day
  const std::string s = p.stem().string();
  const auto t = s.find('T');
  const std::string hms = s.substr(t + 1);
  return std::stoi(hms.substr(0, 2)) * 3600.0 + std::stoi(hms.substr(2, 2)) * 60.0 + std::stod(hms.substr(4));
}

}  // namespace

TEST_CASE("real static desk (pcd-desk): the flow speed is near zero") {
  ACTIOND_REQUIRE_DATA("pcd-desk");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(test::shared_data("pcd-desk")))
    if (e.path().extension() == ".pcd") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() == 3);
  const CameraIntrinsics k{640, 480, 525, 525, 319.5, 239.5};
  flow::FlowParams raw;
  raw.rejection.enabled = false;  // judge the matches themselves
  flow::PersonFlow flow_raw(raw), flow_default{flow::FlowParams{}};
  flow::MaskedCloudBuilder builder;
  DepthImage depth;
  ColorImage color;
  PointCloud cloud;
  std::vector<uint8_t> all(640 * 480, 1);
  for (size_t f = 0; f < files.size(); ++f) {
    const PointCloud pc = io::read_pcd(files[f].string());
    REQUIRE(pc.width == 640);
    pcd_to_images(pc, depth, color);
    builder.build(depth, color, k, all.data(), 0.02f, cloud, 0.3f, 4.0f);
    const double t = pcd_time(files[f]);
    const flow::FlowStats s = flow_raw.compute(cloud, t);
    const flow::FlowStats sd = flow_default.compute(cloud, t);
    if (f == 0) continue;
    std::vector<float> speed;
    for (size_t i = 0; i < flow_raw.flow().size(); ++i)
      if (flow_raw.flow().defined[i]) speed.push_back(flow_raw.flow().norm[i]);
    const float med = median_of(speed);
    MESSAGE("pcd-desk pair " << f - 1 << "->" << f << ": dt " << s.dt << " s, " << s.points << " points, "
                             << s.matched << " reciprocal matches, median speed " << med << " m/s; default "
                             << "rejection keeps " << sd.kept() << " (" << 100.0 * double(sd.kept()) / double(sd.points)
                             << " %)");
    CHECK(s.dt == doctest::Approx(0.25).epsilon(0.1));
    CHECK(s.matched > s.points / 2);
    // 3-8 mm median depth change per 0.25 s is 0.012-0.032 m/s. A 2 cm voxel's centroid moves by
    // a few mm more when its set of pixels changes (edges, dropouts, depth quantisation beyond
    // 2 m): the bound is (8 + 5) mm / 0.25 s = 0.05 m/s. Measured: 0.013 and 0.039 m/s.
    CHECK(med < 0.05f);
    // With the shipped rejection the static scene is (nearly) free of vectors.
    CHECK(double(sd.kept()) < 0.05 * double(sd.points));
  }
}

TEST_CASE("real person turning (kinect-person-turning): the flow is one rotation about a vertical axis") {
  ACTIOND_REQUIRE_DATA("kinect-person-turning");
  const fs::path dir = test::shared_data("kinect-person-turning");
  const CameraIntrinsics k{640, 480, 525, 525, 320, 240};
  // The frame rate is not recorded. The person turns 360 degrees in the 100 frames (the data
  // set's own per-frame R: 3.6 degrees per frame about the camera's y axis); at 10 fps that is
  // 36 deg/s, a calm turn on the spot for a 3-D scan (30 fps would be a brisk 108 deg/s spin,
  // 10 s per turn is what such scans take). We assume 10 fps; the per-frame figures below do not
  // depend on it, only the m/s thresholds do (none is used: min_speed is 0 here).
  const double fps = 10.0;
  flow::FlowParams p;
  p.rejection.min_speed = 0.0;  // a slowly turning body's centre moves little: keep its vectors
  flow::PersonFlow pf(p);
  flow::MaskedCloudBuilder builder;
  PointCloud cloud;
  DepthImage depth;
  ColorImage color;
  std::vector<uint8_t> mask;
  std::vector<double> axis_deg, resid_ratio, deg_per_frame, wy;
  const int step = 3;  // every 3rd pair keeps the sanitizer build fast
  for (int f = 0; f + 1 < 100; f += step) {
    for (int g = f; g <= f + 1; ++g) {
      char name[32];
      std::snprintf(name, sizeof name, "%010d", g);
      const io::Image16 d = io::read_png16((dir / (std::string(name) + "_depth.png")).string());
      const io::Image8 c = io::read_image8((dir / (std::string(name) + ".jpg")).string(), 3);
      const io::Image8 m = io::read_image8((dir / (std::string(name) + "_mask.jpg")).string(), 1);
      depth.width = d.width, depth.height = d.height, depth.unit_m = 0.001f, depth.data = d.data;
      color.width = c.width, color.height = c.height, color.data = c.data;
      mask.resize(m.data.size());
      // The mask's edge pixels fall on the wall behind; keep depths within 0.4 m of the median.
      std::vector<float> z;
      for (size_t i = 0; i < mask.size(); ++i)
        if (m.data[i] >= 128 && d.data[i]) z.push_back(d.data[i] * 0.001f);
      const float zm = median_of(z);
      for (size_t i = 0; i < mask.size(); ++i)
        mask[i] = m.data[i] >= 128 && d.data[i] && std::abs(d.data[i] * 0.001f - zm) < 0.4f;
      builder.build(depth, color, k, mask.data(), 0.01f, cloud);
      const flow::FlowStats s = pf.compute(cloud, g / fps);
      if (g == f) continue;
      REQUIRE(s.has_previous);
      const flow::RigidMotion rm = flow::fit_rigid_motion(pf.flow());
      REQUIRE(rm.points > 300);
      const double wn = rm.w.norm();
      axis_deg.push_back(std::acos(std::min(1.0, std::abs(rm.w.y()) / wn)) * 180 / M_PI);
      resid_ratio.push_back(rm.rms_residual / rm.rms_speed);
      deg_per_frame.push_back(wn / fps * 180 / M_PI);
      wy.push_back(rm.w.y());
    }
  }
  std::vector<float> a(axis_deg.begin(), axis_deg.end()), r(resid_ratio.begin(), resid_ratio.end()),
      w(deg_per_frame.begin(), deg_per_frame.end());
  const size_t same_sign = size_t(std::count_if(wy.begin(), wy.end(), [](double v) { return v > 0; }));
  MESSAGE("person turning, " << a.size() << " pairs: axis to image vertical median " << median_of(a)
                             << " deg (max " << *std::max_element(a.begin(), a.end()) << "), residual/rms speed median "
                             << median_of(r) << ", rotation median " << median_of(w) << " deg/frame, w_y > 0 in "
                             << same_sign << " pairs");
  // Measured (colour weight 0.3, 1 cm leaf, every 3rd pair): axis 4-5 deg from vertical, one
  // sign of w_y in all pairs, residual about 0.8 of the rms speed (the flow is noisy: depth
  // noise and wrong matches), rotation 1.8 deg/frame. The nearest-neighbour flow sees about half
  // of the true 3.6 deg/frame: a body turning about its own axis slides along its surface, and
  // a nearest neighbour recovers the sliding (tangential) part only where colour pins it (the
  // 3-D aperture problem; geometry alone gives 1.2 deg/frame).
  CHECK(median_of(a) < 10.f);
  CHECK(median_of(r) < 0.9f);
  CHECK(median_of(w) > 1.0f);
  CHECK(median_of(w) < 3.6f * 1.2f);
  CHECK(std::max(same_sign, wy.size() - same_sign) >= size_t(0.9 * double(wy.size())));
}
