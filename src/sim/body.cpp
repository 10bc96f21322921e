#include "actiond/sim/body.hpp"

#include <algorithm>
#include <cmath>

namespace actiond::sim {

using Eigen::AngleAxisf;
using Eigen::Matrix3f;
using Eigen::Vector2f;
using Eigen::Vector3f;

namespace {

const char* kJointNames[kJointCount] = {
    "hip_center",     "spine",       "shoulder_center", "head",       "shoulder_left", "elbow_left",
    "wrist_left",     "hand_left",   "shoulder_right",  "elbow_right", "wrist_right",  "hand_right",
    "hip_left",       "knee_left",   "ankle_left",      "foot_left",  "hip_right",     "knee_right",
    "ankle_right",    "foot_right"};

Matrix3f rx(float a) { return AngleAxisf(a, Vector3f::UnitX()).toRotationMatrix(); }
Matrix3f ry(float a) { return AngleAxisf(a, Vector3f::UnitY()).toRotationMatrix(); }
Matrix3f rz(float a) { return AngleAxisf(a, Vector3f::UnitZ()).toRotationMatrix(); }

Eigen::Isometry3f make_iso(const Matrix3f& r, const Vector3f& t) {
  Eigen::Isometry3f m = Eigen::Isometry3f::Identity();
  m.linear() = r;
  m.translation() = t;
  return m;
}

float sq(float x) { return x * x; }

Vector3f rgb(int r, int g, int b) { return Vector3f(r, g, b) / 255.0f; }

// A stable hash of a lattice cell, for speckle patterns.
float cell_noise(int x, int y, int z) {
  uint64_t s = uint64_t(uint32_t(x)) * 0x9E3779B1ull ^ uint64_t(uint32_t(y)) * 0x85EBCA77ull ^
               uint64_t(uint32_t(z)) * 0xC2B2AE3Dull;
  return float(splitmix64(s) >> 40) * (1.0f / 16777216.0f);
}

Vector3f pick(Rng& rng, std::initializer_list<Vector3f> palette) {
  const int i = rng.uniform_int(0, int(palette.size()) - 1);
  return *(palette.begin() + i);
}

Vector3f vary(Rng& rng, const Vector3f& c, float amount) {
  Vector3f v = c * float(rng.uniform(1.0 - amount, 1.0 + amount));
  for (int i = 0; i < 3; ++i) v[i] = std::clamp(v[i] + float(rng.uniform(-amount, amount)) * 0.3f, 0.02f, 0.98f);
  return v;
}

Material cloth(Rng& rng, const Vector3f& base) {
  Material m;
  m.base = vary(rng, base, 0.12f);
  // The second colour: a darker/lighter shade or a contrasting colour.
  m.second = rng.chance(0.5) ? Vector3f(m.base * float(rng.uniform(0.45, 0.75)))
                             : vary(rng, pick(rng, {rgb(230, 230, 225), rgb(30, 30, 35), rgb(180, 40, 40),
                                                    rgb(40, 80, 160), rgb(220, 190, 60)}),
                                    0.1f);
  const double p = rng.uniform();
  m.pattern = p < 0.35 ? Pattern::Plain : p < 0.6 ? Pattern::Stripes : p < 0.8 ? Pattern::Checks : Pattern::Speckle;
  m.scale = float(rng.uniform(0.03, 0.09));
  return m;
}

}  // namespace

const char* joint_name(int joint) { return joint >= 0 && joint < kJointCount ? kJointNames[joint] : "?"; }

Vector3f material_color(const Material& m, const Vector3f& q) {
  const float s = 1.0f / m.scale;
  switch (m.pattern) {
    case Pattern::Plain: {
      // Fine weave noise so that even plain cloth has some texture for colour matching.
      const float n = cell_noise(int(std::floor(q.x() * 160)), int(std::floor(q.y() * 160)),
                                 int(std::floor(q.z() * 160)));
      return m.base * (0.94f + 0.12f * n);
    }
    case Pattern::Stripes: {
      const float f = q.z() * s;
      return (f - std::floor(f)) < 0.5f ? m.base : m.second;
    }
    case Pattern::Checks: {
      const int a = int(std::floor(q.z() * s)), b = int(std::floor((q.x() + q.y()) * s));
      return ((a + b) & 1) ? m.base : m.second;
    }
    case Pattern::Speckle: {
      const float n = cell_noise(int(std::floor(q.x() * s)), int(std::floor(q.y() * s)), int(std::floor(q.z() * s)));
      return n < 0.3f ? m.second : m.base;
    }
    case Pattern::Tiles: {  // floor tiles: squares with dark grout lines (q in the plane's x, y)
      const float fx = q.x() * s - std::floor(q.x() * s), fy = q.y() * s - std::floor(q.y() * s);
      if (fx < 0.03f || fy < 0.03f) return m.second;
      const float n = cell_noise(int(std::floor(q.x() * s)), int(std::floor(q.y() * s)), 7);
      return m.base * (0.92f + 0.16f * n);
    }
    case Pattern::Wood: {
      const float f = q.x() * s + 0.3f * std::sin(q.y() * 40.0f + q.z() * 13.0f);
      const float w = 0.5f + 0.5f * std::sin(f * 6.283185f);
      return m.base * (1.0f - w) + m.second * w;
    }
  }
  return m.base;
}

Actor random_actor(Rng& rng, const std::string& name) {
  Actor a;
  a.name = name;
  a.height = float(rng.uniform(1.50, 1.95));
  a.girth = float(std::clamp(rng.normal(1.05f, 0.12f), 0.85f, 1.3f));
  a.leg_scale = float(rng.uniform(0.95, 1.05));
  a.arm_scale = float(rng.uniform(0.95, 1.05));
  a.shoulder_scale = float(rng.uniform(0.92, 1.08));
  a.hip_scale = float(rng.uniform(0.9, 1.15));
  a.head_scale = float(rng.uniform(0.93, 1.07));
  a.right_handed = rng.chance(0.85);
  a.long_sleeves = rng.chance(0.6);
  a.long_hair = rng.chance(0.35);
  a.skin.base = vary(rng, pick(rng, {rgb(255, 219, 172), rgb(241, 194, 125), rgb(224, 172, 105),
                                     rgb(198, 134, 66), rgb(141, 85, 36), rgb(92, 56, 30)}),
                     0.05f);
  a.skin.second = a.skin.base * 0.9f;
  a.skin.pattern = Pattern::Plain;
  a.hair.base = vary(rng, pick(rng, {rgb(20, 17, 15), rgb(50, 35, 25), rgb(90, 60, 35), rgb(160, 120, 70),
                                     rgb(200, 170, 110), rgb(120, 120, 120)}),
                     0.08f);
  a.hair.second = a.hair.base * 0.8f;
  a.hair.pattern = Pattern::Speckle;
  a.hair.scale = 0.01f;
  // Dark hair absorbs the projector's infrared: real Kinects lose depth on it.
  const float lum = a.hair.base.mean();
  a.hair.ir_dropout = lum < 0.15f ? 0.35f : lum < 0.3f ? 0.12f : 0.0f;
  a.shirt = cloth(rng, pick(rng, {rgb(200, 30, 30), rgb(30, 60, 150), rgb(40, 120, 60), rgb(230, 230, 230),
                                  rgb(30, 30, 30), rgb(240, 200, 40), rgb(120, 60, 140), rgb(250, 130, 40),
                                  rgb(110, 160, 210), rgb(140, 140, 140)}));
  a.trousers = cloth(rng, pick(rng, {rgb(30, 40, 80), rgb(25, 25, 28), rgb(90, 90, 95), rgb(160, 140, 100),
                                     rgb(60, 70, 40), rgb(110, 60, 40), rgb(200, 200, 190)}));
  if (a.trousers.pattern == Pattern::Stripes) a.trousers.pattern = Pattern::Plain;  // rare on trousers
  a.shoes.base = vary(rng, pick(rng, {rgb(20, 20, 20), rgb(240, 240, 240), rgb(90, 50, 30), rgb(40, 40, 120)}), 0.05f);
  a.shoes.second = a.shoes.base * 0.7f;
  a.shoes.pattern = Pattern::Plain;
  return a;
}

std::array<BodyPrimitive, 17> body_primitives(const Actor& a) {
  const float H = a.height, g = a.girth, gs = std::sqrt(g);
  auto ell = [](Segment s, Garment gm, Vector3f c, Vector3f r) {
    BodyPrimitive p;
    p.kind = PrimitiveKind::Ellipsoid, p.segment = s, p.garment = gm, p.a = c, p.radii = r;
    return p;
  };
  auto cap = [](Segment s, Garment gm, Vector3f a0, Vector3f b0, float r) {
    BodyPrimitive p;
    p.kind = PrimitiveKind::Capsule, p.segment = s, p.garment = gm, p.a = a0, p.b = b0, p.radii = {r, r, r};
    return p;
  };
  const Garment fore = a.long_sleeves ? Garment::Shirt : Garment::Skin;
  const float hs = a.head_scale;
  return {
      ell(SegPelvis, Garment::Trousers, {-0.005f * H, 0, 0.005f * H}, {0.068f * H * g, 0.1f * H * g * a.hip_scale, 0.062f * H}),
      ell(SegAbdomen, Garment::Shirt, {0.0f, 0, 0.06f * H}, {0.062f * H * g * g, 0.088f * H * g, 0.075f * H}),
      ell(SegChest, Garment::Shirt, {0.0f, 0, 0.095f * H}, {0.068f * H * g, 0.1f * H * g * a.shoulder_scale, 0.105f * H}),
      // neck and head share the head segment; the head primitive carries the face and hair
      cap(SegHead, Garment::Skin, {0, 0, -0.01f * H}, {0.006f * H, 0, 0.06f * H}, 0.03f * H * gs),
      ell(SegHead, Garment::Head, {0.012f * H, 0, 0.115f * H}, {0.058f * H * hs, 0.049f * H * hs, 0.066f * H * hs}),
      cap(SegUpperArmL, Garment::Shirt, {0, 0, 0}, {0, 0, -a.upper_arm()}, 0.029f * H * g),
      cap(SegForearmL, fore, {0, 0, 0}, {0, 0, -a.forearm()}, 0.022f * H * g),
      ell(SegHandL, Garment::Skin, {0, 0, -0.045f * H}, {0.024f * H, 0.013f * H * gs, 0.048f * H}),
      cap(SegUpperArmR, Garment::Shirt, {0, 0, 0}, {0, 0, -a.upper_arm()}, 0.029f * H * g),
      cap(SegForearmR, fore, {0, 0, 0}, {0, 0, -a.forearm()}, 0.022f * H * g),
      ell(SegHandR, Garment::Skin, {0, 0, -0.045f * H}, {0.024f * H, 0.013f * H * gs, 0.048f * H}),
      cap(SegThighL, Garment::Trousers, {0, 0, -0.01f * H}, {0, 0, -a.thigh()}, 0.046f * H * g),
      cap(SegShankL, Garment::Trousers, {0, 0, 0}, {0, 0, -a.shank() + 0.01f * H}, 0.032f * H * g),
      ell(SegFootL, Garment::Shoes, {0.036f * H, 0, -0.019f * H}, {0.078f * H, 0.029f * H * gs, 0.021f * H}),
      cap(SegThighR, Garment::Trousers, {0, 0, -0.01f * H}, {0, 0, -a.thigh()}, 0.046f * H * g),
      cap(SegShankR, Garment::Trousers, {0, 0, 0}, {0, 0, -a.shank() + 0.01f * H}, 0.032f * H * g),
      ell(SegFootR, Garment::Shoes, {0.036f * H, 0, -0.019f * H}, {0.078f * H, 0.029f * H * gs, 0.021f * H}),
  };
}

SurfaceLook body_look(const Actor& a, const BodyPrimitive& p, const Vector3f& q) {
  switch (p.garment) {
    case Garment::Skin: return {material_color(a.skin, q), 0.0f};
    case Garment::Shirt: return {material_color(a.shirt, q), 0.0f};
    case Garment::Trousers: return {material_color(a.trousers, q), 0.0f};
    case Garment::Shoes: return {material_color(a.shoes, q), 0.0f};
    case Garment::Head: {
      // Normalised coordinates on the head ellipsoid: x forward, z up.
      const Vector3f n = (q - p.a).cwiseQuotient(p.radii);
      const bool hair = n.z() > 0.35f - 0.15f * n.x() || (n.x() < -0.25f && n.z() > (a.long_hair ? -1.2f : -0.3f)) ||
                        (a.long_hair && n.x() < 0.2f && std::abs(n.y()) > 0.75f && n.z() > -0.5f);
      if (hair) return {material_color(a.hair, q), a.hair.ir_dropout};
      // Eyes and mouth: small dark spots on the face.
      if (n.x() > 0.75f) {
        if (std::abs(std::abs(n.y()) - 0.35f) < 0.12f && std::abs(n.z() - 0.12f) < 0.08f)
          return {Vector3f(0.12f, 0.1f, 0.1f), 0.0f};
        if (std::abs(n.y()) < 0.22f && std::abs(n.z() + 0.45f) < 0.06f) return {a.skin.base * 0.55f, 0.0f};
      }
      return {material_color(a.skin, q), 0.0f};
    }
  }
  return {a.skin.base, 0.0f};
}

Pose blend(const Pose& a, const Pose& b, float w) {
  auto l = [w](float x, float y) { return x + w * (y - x); };
  Pose r;
  r.root = a.root + w * (b.root - a.root);
  float dy = std::remainder(b.yaw - a.yaw, 6.2831853f);
  r.yaw = a.yaw + w * dy;
  r.pelvis_pitch = l(a.pelvis_pitch, b.pelvis_pitch), r.pelvis_roll = l(a.pelvis_roll, b.pelvis_roll);
  r.spine_pitch = l(a.spine_pitch, b.spine_pitch), r.spine_roll = l(a.spine_roll, b.spine_roll);
  r.spine_yaw = l(a.spine_yaw, b.spine_yaw);
  r.chest_pitch = l(a.chest_pitch, b.chest_pitch), r.chest_roll = l(a.chest_roll, b.chest_roll);
  r.chest_yaw = l(a.chest_yaw, b.chest_yaw);
  r.neck_pitch = l(a.neck_pitch, b.neck_pitch), r.neck_roll = l(a.neck_roll, b.neck_roll);
  r.neck_yaw = l(a.neck_yaw, b.neck_yaw);
  for (int s = 0; s < 2; ++s) {
    for (auto [x, y, o] : {std::tuple{&a.arm[s], &b.arm[s], &r.arm[s]}, std::tuple{&a.leg[s], &b.leg[s], &r.leg[s]}}) {
      o->flex = l(x->flex, y->flex), o->abd = l(x->abd, y->abd), o->twist = l(x->twist, y->twist);
      o->bend = l(x->bend, y->bend), o->end = l(x->end, y->end);
    }
  }
  return r;
}

BodyState forward_kinematics(const Actor& a, const Pose& p) {
  BodyState st;
  const float H = a.height;
  const Matrix3f Rp = rz(p.yaw) * ry(p.pelvis_pitch) * rx(p.pelvis_roll);
  st.segment[SegPelvis] = make_iso(Rp, p.root);
  const Matrix3f Ra = Rp * rz(p.spine_yaw) * ry(p.spine_pitch) * rx(p.spine_roll);
  const Vector3f abd0 = p.root + Rp * Vector3f(0, 0, 0.01f * H);
  st.segment[SegAbdomen] = make_iso(Ra, abd0);
  const Vector3f chest0 = abd0 + Ra * Vector3f(0, 0, a.abdomen());
  const Matrix3f Rc = Ra * rz(p.chest_yaw) * ry(p.chest_pitch) * rx(p.chest_roll);
  st.segment[SegChest] = make_iso(Rc, chest0);
  const Vector3f neck0 = chest0 + Rc * Vector3f(0, 0, a.chest());
  const Matrix3f Rh = Rc * rz(p.neck_yaw) * ry(p.neck_pitch) * rx(p.neck_roll);
  st.segment[SegHead] = make_iso(Rh, neck0);
  st.joint[HipCenter] = p.root;
  st.joint[Spine] = chest0;
  st.joint[ShoulderCenter] = neck0;
  st.joint[Head] = neck0 + Rh * Vector3f(0.012f * H, 0, 0.115f * H * a.head_scale);

  for (int s = 0; s < 2; ++s) {
    const float side = s == 0 ? 1.0f : -1.0f;
    const int off = s == 0 ? 0 : 3;
    const int joff = s == 0 ? 0 : 4;
    const Limb& arm = p.arm[s];
    const Vector3f sh = chest0 + Rc * Vector3f(-0.005f * H, side * a.shoulder_half(), a.chest() - 0.025f * H);
    const Matrix3f Ru = Rc * ry(-arm.flex) * rx(side * arm.abd) * rz(side * arm.twist);
    const Vector3f el = sh + Ru * Vector3f(0, 0, -a.upper_arm());
    const Matrix3f Rf = Ru * ry(-arm.bend);
    const Vector3f wr = el + Rf * Vector3f(0, 0, -a.forearm());
    const Matrix3f Rw = Rf * ry(-arm.end);
    st.segment[SegUpperArmL + off] = make_iso(Ru, sh);
    st.segment[SegForearmL + off] = make_iso(Rf, el);
    st.segment[SegHandL + off] = make_iso(Rw, wr);
    st.joint[ShoulderLeft + joff] = sh;
    st.joint[ElbowLeft + joff] = el;
    st.joint[WristLeft + joff] = wr;
    st.joint[HandLeft + joff] = wr + Rw * Vector3f(0, 0, -0.045f * H);

    const Limb& leg = p.leg[s];
    const Vector3f hip = p.root + Rp * Vector3f(0, side * a.hip_half(), 0);
    const Matrix3f Rt = Rp * ry(-leg.flex) * rx(side * leg.abd) * rz(side * leg.twist);
    const Vector3f kn = hip + Rt * Vector3f(0, 0, -a.thigh());
    const Matrix3f Rs = Rt * ry(leg.bend);
    const Vector3f an = kn + Rs * Vector3f(0, 0, -a.shank());
    const Matrix3f Rfo = Rs * ry(-leg.end);
    st.segment[SegThighL + off] = make_iso(Rt, hip);
    st.segment[SegShankL + off] = make_iso(Rs, kn);
    st.segment[SegFootL + off] = make_iso(Rfo, an);
    st.joint[HipLeft + joff] = hip;
    st.joint[KneeLeft + joff] = kn;
    st.joint[AnkleLeft + joff] = an;
    st.joint[FootLeft + joff] = an + Rfo * Vector3f(0.09f * H, 0, -0.025f * H);
  }
  return st;
}

float sole_height(const Actor& a, const BodyState& st) {
  const float H = a.height;
  const Vector3f c(0.036f * H, 0, -0.019f * H), r(0.078f * H, 0.029f * H * std::sqrt(a.girth), 0.021f * H);
  float lo = 1e9f;
  for (int s : {SegFootL, SegFootR}) {
    const auto& T = st.segment[s];
    const Vector3f w = T * c;
    const Eigen::RowVector3f row = T.linear().row(2);
    const float ext = std::sqrt(sq(row.x() * r.x()) + sq(row.y() * r.y()) + sq(row.z() * r.z()));
    lo = std::min(lo, w.z() - ext);
  }
  return lo;
}

float lowest_point(const Actor& a, const BodyState& st) {
  float lo = 1e9f;
  for (const BodyPrimitive& p : body_primitives(a)) {
    const auto& T = st.segment[p.segment];
    if (p.kind == PrimitiveKind::Capsule) {
      lo = std::min(lo, std::min((T * p.a).z(), (T * p.b).z()) - p.radii.x());
      continue;
    }
    // An ellipsoid's lowest point: its centre minus its half extent along world z.
    const Eigen::RowVector3f row = T.linear().row(2);
    const float ext = std::sqrt(sq(row.x() * p.radii.x()) + sq(row.y() * p.radii.y()) + sq(row.z() * p.radii.z()));
    lo = std::min(lo, (T * p.a).z() - ext);
  }
  return lo;
}

Vector2f leg_ik(const Actor& a, const Vector2f& hip, const Vector2f& ankle) {
  const float L1 = a.thigh(), L2 = a.shank();
  const Vector2f d = ankle - hip;
  float D = std::clamp(d.norm(), std::abs(L1 - L2) + 1e-4f, L1 + L2 - 1e-4f);
  const float psi = std::atan2(d.x(), -d.y());  // direction hip->ankle from straight down, forward positive
  const float alpha = std::acos(std::clamp((L1 * L1 + D * D - L2 * L2) / (2 * L1 * D), -1.0f, 1.0f));
  const float phi_t = psi + alpha;
  const Vector2f knee = hip + L1 * Vector2f(std::sin(phi_t), -std::cos(phi_t));
  const Vector2f k2a = ankle - knee;
  const float phi_s = std::atan2(k2a.x(), -k2a.y());
  return {phi_t, phi_s};
}

}  // namespace actiond::sim
