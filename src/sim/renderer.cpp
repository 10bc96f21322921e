#include "actiond/sim/renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

namespace actiond::sim {

using Eigen::Matrix3f;
using Eigen::Vector3f;

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNear = 0.05f;

struct Rect {
  int u0 = 0, u1 = -1, v0 = 0, v1 = -1;  // inclusive; empty when u1 < u0
  bool empty() const { return u1 < u0 || v1 < v0; }
  void unite(const Rect& o) {
    if (o.empty()) return;
    if (empty()) {
      *this = o;
      return;
    }
    u0 = std::min(u0, o.u0), u1 = std::max(u1, o.u1), v0 = std::min(v0, o.v0), v1 = std::max(v1, o.v1);
  }
};

// The pixels covered by the projection of an axis-aligned camera-frame box (conservative).
Rect project_box(const CameraIntrinsics& k, const Vector3f& lo, const Vector3f& hi) {
  Rect r;
  if (hi.z() < kNear) return r;  // behind the camera
  if (lo.z() < kNear) return {0, k.width - 1, 0, k.height - 1};
  float umin = kInf, umax = -kInf, vmin = kInf, vmax = -kInf;
  for (int i = 0; i < 8; ++i) {
    const Vector3f p((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
    const float u = float(k.fx * p.x() / p.z() + k.cx), v = float(k.fy * p.y() / p.z() + k.cy);
    umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
  }
  r.u0 = std::max(0, int(std::floor(umin)));
  r.u1 = std::min(k.width - 1, int(std::ceil(umax)));
  r.v0 = std::max(0, int(std::floor(vmin)));
  r.v1 = std::min(k.height - 1, int(std::ceil(vmax)));
  return r;
}

// A body primitive placed in the camera frame for one frame.
struct CamPrim {
  PrimitiveKind kind;
  int segment;
  // ellipsoid: unit-sphere space o' = M (-c), d' = M d with M = diag(1/r) R^T
  Matrix3f M;
  Vector3f o;
  float cc;
  // capsule
  Vector3f a, ba;
  float r, baba, baoa, oaoa;
  Rect rect;
};

inline float sq(float x) { return x * x; }

}  // namespace

void RenderBuffers::resize(int w, int h) {
  width = w, height = h;
  const size_t n = size_t(w) * h;
  z.assign(n, kInf);
  owner.assign(n, 0);
  color.assign(3 * n, 0.0f);
  incidence.assign(n, 1.0f);
  ir_dropout.assign(n, 0.0f);
  flow.assign(3 * n, 0.0f);
}

Renderer::Renderer(const CameraIntrinsics& k) : k_(k) {
  ray_x_.resize(k.width);
  ray_y_.resize(k.height);
  for (int u = 0; u < k.width; ++u) ray_x_[u] = float((u - k.cx) / k.fx);
  for (int v = 0; v < k.height; ++v) ray_y_[v] = float((v - k.cy) / k.fy);
  static_.resize(k.width, k.height);
  buf_.resize(k.width, k.height);
  prim_.assign(size_t(k.width) * k.height, 0);
}

void Renderer::prepare_static(const Scene& scene) {
  const int W = k_.width, H = k_.height;
  static_.resize(W, H);
  const Eigen::Isometry3f Twc = scene.camera.world_from_camera();
  const Matrix3f R = Twc.linear();
  const Vector3f cam = Twc.translation();
  const Vector3f light = scene.light_dir.normalized();
  const Room& room = scene.room;
  // Room planes with inward normals: n . p + d >= 0 inside (world).
  struct Plane {
    Vector3f n;
    float d;
    const Material* m;
    int axis_u, axis_v;  // world axes that span the plane (texture coordinates)
  };
  const Plane planes[6] = {{{0, 0, 1}, 0, &room.floor, 0, 1},
                           {{0, 0, -1}, room.height, &room.ceiling, 0, 1},
                           {{0, -1, 0}, room.y_max, &room.wall, 0, 2},
                           {{0, 1, 0}, -room.y_min, &room.wall, 0, 2},
                           {{1, 0, 0}, -room.x_min, &room.wall, 1, 2},
                           {{-1, 0, 0}, room.x_max, &room.wall, 1, 2}};
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const Vector3f dw = R * Vector3f(ray_x_[u], ray_y_[v], 1.0f);
      float best = kInf;
      int bi = -1;
      for (int i = 0; i < 6; ++i) {
        const float nd = planes[i].n.dot(dw);
        if (nd >= 0) continue;
        const float t = -(planes[i].n.dot(cam) + planes[i].d) / nd;
        if (t > 0 && t < best) best = t, bi = i;
      }
      const size_t idx = size_t(v) * W + u;
      if (bi < 0) continue;
      const Vector3f pw = cam + best * dw;
      const Plane& pl = planes[bi];
      const Vector3f q(pw[pl.axis_u], pw[pl.axis_v], 0.0f);
      const float inc = -pl.n.dot(dw) / dw.norm();
      const Vector3f c = material_color(*pl.m, q) * (scene.ambient + (1 - scene.ambient) * std::max(0.0f, pl.n.dot(light)));
      static_.z[idx] = best;
      static_.incidence[idx] = inc;
      for (int ch = 0; ch < 3; ++ch) static_.color[3 * idx + ch] = c[ch];
    }
  // Furniture: slab test in each box's own frame, over its projected bounding rectangle.
  const Eigen::Isometry3f Tcw = Twc.inverse();
  for (const Box& b : scene.furniture) {
    const Matrix3f Rb = Eigen::AngleAxisf(b.yaw, Vector3f::UnitZ()).toRotationMatrix();
    Vector3f lo(kInf, kInf, kInf), hi(-kInf, -kInf, -kInf);
    for (int i = 0; i < 8; ++i) {
      const Vector3f corner(i & 1 ? b.half.x() : -b.half.x(), i & 2 ? b.half.y() : -b.half.y(),
                            i & 4 ? b.half.z() : -b.half.z());
      const Vector3f pc = Tcw * (b.center + Rb * corner);
      lo = lo.cwiseMin(pc), hi = hi.cwiseMax(pc);
    }
    const Rect r = project_box(k_, lo, hi);
    if (r.empty()) continue;
    const Matrix3f Rl = Rb.transpose() * R;  // camera ray -> box frame
    const Vector3f ol = Rb.transpose() * (cam - b.center);
    for (int v = r.v0; v <= r.v1; ++v)
      for (int u = r.u0; u <= r.u1; ++u) {
        const Vector3f dl = Rl * Vector3f(ray_x_[u], ray_y_[v], 1.0f);
        float tn = -kInf, tf = kInf;
        int axis = 0;
        for (int a = 0; a < 3; ++a) {
          const float inv = 1.0f / dl[a];
          float t0 = (-b.half[a] - ol[a]) * inv, t1 = (b.half[a] - ol[a]) * inv;
          if (t0 > t1) std::swap(t0, t1);
          if (t0 > tn) tn = t0, axis = a;
          tf = std::min(tf, t1);
        }
        if (tn > tf || tn <= kNear) continue;
        const size_t idx = size_t(v) * W + u;
        if (tn >= static_.z[idx]) continue;
        Vector3f nl = Vector3f::Zero();
        nl[axis] = dl[axis] > 0 ? -1.0f : 1.0f;
        const Vector3f nw = Rb * nl;
        const Vector3f pl = ol + tn * dl;
        const Vector3f dw = R * Vector3f(ray_x_[u], ray_y_[v], 1.0f);
        const Vector3f c = material_color(b.material, pl) * (scene.ambient + (1 - scene.ambient) * std::max(0.0f, nw.dot(light)));
        static_.z[idx] = tn;
        static_.incidence[idx] = std::abs(nw.dot(dw)) / dw.norm();
        for (int ch = 0; ch < 3; ++ch) static_.color[3 * idx + ch] = c[ch];
      }
  }
  buf_ = static_;
  std::fill(prim_.begin(), prim_.end(), uint8_t(0));
}

namespace {

// One person in the camera frame for one frame.
struct PersonFrame {
  std::array<Eigen::Isometry3f, kSegmentCount> Tinv;  // segment from camera
  std::array<Matrix3f, kSegmentCount> VM;             // velocity = VM X + Vb (camera frame)
  std::array<Vector3f, kSegmentCount> Vb;
  std::array<BodyPrimitive, 17> prims;
  std::array<CamPrim, 17> cam;
  const Person* person;
};

// A body primitive in the camera frame (Tc: its segment's camera-frame pose), with the
// rectangle of pixels it may cover.
CamPrim place_primitive(const BodyPrimitive& bp, const Eigen::Isometry3f& Tc, const CameraIntrinsics& k) {
  CamPrim cp;
  cp.kind = bp.kind;
  cp.segment = bp.segment;
  Vector3f lo, hi;
  if (bp.kind == PrimitiveKind::Ellipsoid) {
    const Vector3f c = Tc * bp.a;
    const Matrix3f Rr = Tc.linear();
    cp.M = bp.radii.cwiseInverse().asDiagonal() * Rr.transpose();
    cp.o = cp.M * (-c);
    cp.cc = cp.o.squaredNorm() - 1.0f;
    Vector3f ext;
    for (int i = 0; i < 3; ++i)
      ext[i] = std::sqrt(sq(Rr(i, 0) * bp.radii.x()) + sq(Rr(i, 1) * bp.radii.y()) + sq(Rr(i, 2) * bp.radii.z()));
    lo = c - ext, hi = c + ext;
  } else {
    const Vector3f a = Tc * bp.a, b = Tc * bp.b;
    cp.a = a;
    cp.ba = b - a;
    cp.r = bp.radii.x();
    cp.baba = cp.ba.squaredNorm();
    cp.baoa = cp.ba.dot(-a);
    cp.oaoa = a.squaredNorm();
    const Vector3f rr(cp.r, cp.r, cp.r);
    lo = a.cwiseMin(b) - rr, hi = a.cwiseMax(b) + rr;
  }
  cp.rect = project_box(k, lo, hi);
  return cp;
}

// Places `person` at t in the camera frame (Tcw: camera from world): each segment's transform and
// velocity field (the central difference over t +- dt), and its primitives. Returns its snapshot.
PersonSnapshot place_person(const Person& person, const Eigen::Isometry3f& Tcw, double t, double dt,
                            const CameraIntrinsics& k, PersonFrame& pf) {
  pf.person = &person;
  const BodyState s0 = forward_kinematics(person.actor, person.pose(t));
  const BodyState sm = forward_kinematics(person.actor, person.pose(t - dt));
  const BodyState sp = forward_kinematics(person.actor, person.pose(t + dt));
  PersonSnapshot snap;
  snap.id = person.id;
  snap.action = person.action_at(t);
  for (int j = 0; j < kJointCount; ++j) snap.joints[j] = Tcw * s0.joint[j];
  for (int s = 0; s < kSegmentCount; ++s) {
    const Eigen::Isometry3f Tc = Tcw * s0.segment[s];
    pf.Tinv[s] = Tc.inverse();
    const Eigen::Isometry3f Tp = Tcw * sp.segment[s], Tm = Tcw * sm.segment[s];
    const Matrix3f dR = (Tp.linear() - Tm.linear()) / float(2 * dt);
    const Vector3f dT = (Tp.translation() - Tm.translation()) / float(2 * dt);
    // v(X) = dR q + dT with q = Tinv X
    pf.VM[s] = dR * pf.Tinv[s].linear();
    pf.Vb[s] = dR * pf.Tinv[s].translation() + dT;
  }
  pf.prims = body_primitives(person.actor);
  for (size_t i = 0; i < pf.prims.size(); ++i)
    pf.cam[i] = place_primitive(pf.prims[i], pf.Tinv[pf.prims[i].segment].inverse(), k);
  return snap;
}

// The rays of the image (x and y at z = 1) and the buffers a cast writes.
struct CastTarget {
  const std::vector<float>& ray_x;
  const std::vector<float>& ray_y;
  int width;
  RenderBuffers& buf;
  std::vector<uint8_t>& prim;  // primitive index per person pixel

  void hit(size_t i, float tz, uint16_t id, size_t k) {
    if (tz > kNear && tz < buf.z[i]) buf.z[i] = tz, buf.owner[i] = id, prim[i] = uint8_t(k);
  }
};

void cast_ellipsoid(const CamPrim& cp, uint16_t id, size_t k, CastTarget& out) {
  const Rect& r = cp.rect;
  for (int v = r.v0; v <= r.v1; ++v) {
    const float dy = out.ray_y[v];
    const size_t row = size_t(v) * out.width;
    const Vector3f base = dy * cp.M.col(1) + cp.M.col(2);
    const Vector3f cx = cp.M.col(0);
    for (int u = r.u0; u <= r.u1; ++u) {
      const Vector3f d = out.ray_x[u] * cx + base;
      const float A = d.squaredNorm(), B = cp.o.dot(d);
      const float disc = B * B - A * cp.cc;
      if (disc < 0) continue;
      out.hit(row + u, (-B - std::sqrt(disc)) / A, id, k);
    }
  }
}

void cast_capsule(const CamPrim& cp, uint16_t id, size_t k, CastTarget& out) {
  const Rect& r = cp.rect;
  for (int v = r.v0; v <= r.v1; ++v) {
    const float dy = out.ray_y[v];
    const size_t row = size_t(v) * out.width;
    const Vector3f oa = -cp.a;
    for (int u = r.u0; u <= r.u1; ++u) {
      const Vector3f d(out.ray_x[u], dy, 1.0f);
      const float rdrd = d.squaredNorm(), bard = cp.ba.dot(d), rdoa = d.dot(oa);
      const float A = cp.baba * rdrd - bard * bard;
      const float B = cp.baba * rdoa - cp.baoa * bard;
      const float C = cp.baba * cp.oaoa - cp.baoa * cp.baoa - cp.r * cp.r * cp.baba;
      const float h = B * B - A * C;
      if (h < 0) continue;
      float tz = (-B - std::sqrt(h)) / A;
      const float y = cp.baoa + tz * bard;
      if (!(y > 0 && y < cp.baba)) {  // beyond the cylinder: one of the end spheres
        const Vector3f oc = y <= 0 ? oa : Vector3f(-cp.a - cp.ba);
        const float b2 = d.dot(oc), c2 = oc.squaredNorm() - cp.r * cp.r;
        const float h2 = b2 * b2 - rdrd * c2;
        if (h2 <= 0) continue;
        tz = (-b2 - std::sqrt(h2)) / rdrd;
      }
      out.hit(row + u, tz, id, k);
    }
  }
}

// The person's pixels (those it owns after the cast): normal, colour from the texture in segment
// coordinates, velocity.
void shade_person(const PersonFrame& pf, const Scene& scene, const Vector3f& light_c, CastTarget& out) {
  Rect all;
  for (const CamPrim& cp : pf.cam) all.unite(cp.rect);
  if (all.empty()) return;
  RenderBuffers& buf = out.buf;
  for (int v = all.v0; v <= all.v1; ++v)
    for (int u = all.u0; u <= all.u1; ++u) {
      const size_t i = size_t(v) * out.width + u;
      if (buf.owner[i] != pf.person->id) continue;
      const int k = out.prim[i];
      const CamPrim& cp = pf.cam[k];
      const Vector3f d(out.ray_x[u], out.ray_y[v], 1.0f);
      const Vector3f X = buf.z[i] * d;
      Vector3f n;
      if (cp.kind == PrimitiveKind::Ellipsoid) {
        const Vector3f ps = cp.o + buf.z[i] * (cp.M * d);  // unit-sphere point
        n = (cp.M.transpose() * ps).normalized();
      } else {
        const float h = std::clamp((X - cp.a).dot(cp.ba) / cp.baba, 0.0f, 1.0f);
        n = (X - (cp.a + h * cp.ba)).normalized();
      }
      const Vector3f q = pf.Tinv[cp.segment] * X;
      const SurfaceLook look = body_look(pf.person->actor, pf.prims[k], q);
      const float shade = scene.ambient + (1 - scene.ambient) * std::max(0.0f, n.dot(light_c));
      const Vector3f vel = pf.VM[cp.segment] * X + pf.Vb[cp.segment];
      buf.incidence[i] = std::max(0.0f, -n.dot(d) / d.norm());
      buf.ir_dropout[i] = look.ir_dropout;
      for (int c = 0; c < 3; ++c) buf.color[3 * i + c] = look.color[c] * shade, buf.flow[3 * i + c] = vel[c];
    }
}

// Restores the pixels the people covered last frame (everything else is still static).
void restore_static(const RenderBuffers& from, RenderBuffers& buf) {
  const size_t n = size_t(buf.width) * buf.height;
  for (size_t i = 0; i < n; ++i) {
    if (buf.owner[i] == 0) continue;
    buf.z[i] = from.z[i];
    buf.owner[i] = 0;
    buf.incidence[i] = from.incidence[i];
    buf.ir_dropout[i] = 0.0f;
    for (int c = 0; c < 3; ++c) buf.color[3 * i + c] = from.color[3 * i + c], buf.flow[3 * i + c] = 0.0f;
  }
}

}  // namespace

void Renderer::render(const Scene& scene, double t, double dt) {
  restore_static(static_, buf_);
  const Eigen::Isometry3f Tcw = scene.camera.world_from_camera().inverse();
  const Vector3f light_c = (Tcw.linear() * scene.light_dir).normalized();
  people_.clear();
  thread_local std::vector<PersonFrame> frames;
  frames.resize(scene.people.size());
  for (size_t pi = 0; pi < scene.people.size(); ++pi)
    people_.push_back(place_person(scene.people[pi], Tcw, t, dt, k_, frames[pi]));
  // Cast: every primitive over its rectangle, nearest hit wins.
  CastTarget out{ray_x_, ray_y_, k_.width, buf_, prim_};
  for (const PersonFrame& pf : frames)
    for (size_t k = 0; k < pf.cam.size(); ++k) {
      const CamPrim& cp = pf.cam[k];
      if (cp.rect.empty()) continue;
      if (cp.kind == PrimitiveKind::Ellipsoid)
        cast_ellipsoid(cp, pf.person->id, k, out);
      else
        cast_capsule(cp, pf.person->id, k, out);
    }
  for (const PersonFrame& pf : frames) shade_person(pf, scene, light_c, out);
}

}  // namespace actiond::sim
