#include "actiond/recognition/training.hpp"

#include "recognition/synthetic_flow.hpp"
#include "recognition/thesis_setting.hpp"
#include "test_support.hpp"

#include <set>

using namespace actiond::recognition;

namespace {

// A track of n frames whose descriptor is one value: the frame index (so a window shows where it
// was cut), labelled by `labels`.
LabelledClip labelled_track(const std::vector<int>& labels) {
  LabelledClip c;
  c.actor = "scene";
  for (size_t i = 0; i < labels.size(); ++i) c.frames.push_back(Eigen::VectorXf::Constant(1, float(i)));
  c.frame_labels = labels;
  return c;
}

}  // namespace

TEST_CASE("scene windows: one label per window; straddling windows left out or made transitions") {
  WindowParams w = actiond::test::thesis_window();
  w.length = 4, w.sliding_stride = 2;
  // Frames 0-5 action 0, 6-11 action 1, frame 12 unknown, 13-16 action 1.
  std::vector<int> labels = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, -1, 1, 1, 1, 1};
  const LabelledClip track = labelled_track(labels);
  std::vector<Eigen::VectorXf> seqs;
  std::vector<int> got;
  scene_sequences(track, w, {}, seqs, got);
  // Windows start at 0, 2, 4, ..., 12: 0 and 2 are action 0, 4 straddles, 6 and 8 are action 1,
  // 10 and 12 hold the unknown frame.
  REQUIRE(got == std::vector<int>{0, 0, 1, 1});
  CHECK(seqs[2](0) == 6.f);
  CHECK(seqs[2].size() == 4);

  seqs.clear(), got.clear();
  SceneWindows how;
  how.transition = 2;
  scene_sequences(track, w, how, seqs, got);
  CHECK(got == std::vector<int>{0, 0, 2, 1, 1});
}

TEST_CASE("training mixes isolated clips and scene tracks; a clip is never classified as a transition") {
  WindowParams w = actiond::test::thesis_window();
  w.length = 4, w.sliding_stride = 1;
  ClassifierParams cp;
  cp.type = ClassifierType::nn, cp.pca_variance = 0;
  DescriptorParams d = actiond::test::thesis_descriptor();
  d.nx = d.ny = d.nz = 1, d.occupancy = false;  // 3 values a frame
  // Class 0 near 0, class 1 near 10; the scene's transition windows lie between.
  LabelledClip a, b;
  a.label = 0, b.label = 1;
  for (int i = 0; i < 8; ++i) {
    a.frames.push_back(Eigen::VectorXf::Constant(3, 0.1f * float(i % 3)));
    b.frames.push_back(Eigen::VectorXf::Constant(3, 10.f + 0.1f * float(i % 3)));
  }
  LabelledClip scene;
  std::vector<int> labels;
  for (int i = 0; i < 12; ++i) {
    scene.frames.push_back(Eigen::VectorXf::Constant(3, i < 6 ? 0.f : 10.f));
    labels.push_back(i < 6 ? 0 : 1);
  }
  scene.frame_labels = labels;
  SceneWindows how;
  how.transition = 2;
  auto model = train_model({&a, &b, &scene}, {"x", "y", kTransitionClass}, d, w, cp, "", how);
  CHECK(model.classes.back() == kTransitionClass);
  // Clip-level: a clip that is all transition-like windows still gets a real class.
  FrameDescriptors clip;
  for (int i = 0; i < 8; ++i) clip.push_back(Eigen::VectorXf::Constant(3, i < 4 ? 0.f : 10.f));
  auto p = classify_clip(model, clip);
  CHECK(p.label >= 0);
  CHECK(p.label != 2);
}

TEST_CASE("training views: the descriptor turned by + and - the augmentation angle sees the person from beside the camera") {
  DescriptorParams d;
  d.features = Features::dmm, d.nx = 12, d.ny = 8, d.nz = 16, d.facing = Facing::none, d.occupancy = true;
  ClassifierParams c;
  CHECK(training_views(d, c).size() == 1);
  c.augment_turn_deg = 15;
  const auto views = training_views(d, c);
  REQUIRE(views.size() == 3);
  // Recognition sees the turned views too only with test_turns.
  CHECK(test_views(d, c) == std::vector<DescriptorParams>{d});
  c.test_turns = true;
  CHECK(test_views(d, c) == views);
  CHECK(views[0] == d);
  CHECK(views[1].turn_deg == 15.0);
  CHECK(views[2].turn_deg == -15.0);
  // A person facing the camera (yaw pi/2 faces +y, away from it with ground axes): turning the box
  // by a quarter turn puts the shoulders along the depth axis of the box; a full turn is no turn.
  actiond::test::PersonPose pose;
  pose.points = 3000;
  const auto cloud = actiond::test::make_person(pose, 4);
  auto maps = [&](double turn) {
    DescriptorParams p = d;
    p.turn_deg = turn;
    VoxelDescriptor desc(p);
    Eigen::VectorXf out;
    REQUIRE(desc.compute(cloud, out));
    return out;
  };
  const Eigen::VectorXf straight = maps(0), turned = maps(views[1].turn_deg), full = maps(360);
  CHECK((straight - turned).norm() > 0.1f);
  CHECK((straight - full).norm() < 1e-4f);
  // Occupancy of the top map (lateral x depth): the shoulders span more lateral than depth cells
  // straight on, the other way round after a quarter turn.
  auto spread = [&](const Eigen::VectorXf& v, bool lateral) {
    const int maps = 12 * 16 + 8 * 16 + 12 * 8;  // front, side, top
    const int off = maps + 12 * 16 + 8 * 16;     // the motion maps, then the front and side occupancy
    std::set<int> used;
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 12; ++x)
        if (v(off + y * 12 + x) > 0) used.insert(lateral ? x : y);
    return used.size();
  };
  const Eigen::VectorXf quarter = maps(90);
  CHECK(spread(straight, true) > spread(straight, false));
  CHECK(spread(quarter, true) < spread(quarter, false));
}
