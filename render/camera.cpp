#include "render/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "render/snapshot.h"
#include "common/units.h"

namespace stalklab::render {

// ---- matrices ----------------------------------------------------------------------------------------------------

Eigen::Matrix4d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d f = (target - eye).normalized();
  const Eigen::Vector3d s = f.cross(up).normalized();
  const Eigen::Vector3d u = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}

Eigen::Matrix4d perspective(double fov_y_rad, double aspect, double near_m, double far_m) {
  const double f = 1.0 / std::tan(0.5 * fov_y_rad);
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 0) = f / aspect;
  m(1, 1) = f;
  m(2, 2) = (far_m + near_m) / (near_m - far_m);
  m(2, 3) = 2.0 * far_m * near_m / (near_m - far_m);
  m(3, 2) = -1.0;
  return m;
}

Eigen::Matrix4d CameraView::view() const { return look_at(eye, target, up); }

Eigen::Matrix4d CameraView::projection() const {
  return perspective(units::radians(fov_y_deg), aspect(), near_m, far_m);
}

bool CameraView::project(const Eigen::Vector3d& p, Eigen::Vector2d& pixel, double* depth) const {
  const Eigen::Vector4d clip = projection() * view() * p.homogeneous();
  if (!(clip.w() > 0.0)) return false;
  const Eigen::Vector3d ndc = clip.head<3>() / clip.w();
  pixel.x() = 0.5 * (ndc.x() + 1.0) * width;
  pixel.y() = 0.5 * (1.0 - ndc.y()) * height;  // image rows run downward
  if (depth) *depth = 0.5 * ndc.z() + 0.5;
  return true;
}

// ---- framing -----------------------------------------------------------------------------------------------------

Box3 particle_bounds(const Snapshot& s) {
  Box3 b;
  for (int p = 0; p < s.n_particles(); ++p) {
    const Eigen::Vector3d c = s.position[p].cast<double>();
    const double r = s.radius[p];
    b.expand(c - Eigen::Vector3d::Constant(r));
    b.expand(c + Eigen::Vector3d::Constant(r));
  }
  return b;
}

Box3 mesh_bounds(const Snapshot& s) {
  Box3 b;
  for (const MeshSnapshot& m : s.meshes)
    for (const auto& v : m.vertices) b.expand(v.cast<double>());
  return b;
}

Box3 framing_box(const Snapshot& s, const RenderSettings& settings) {
  if (!settings.frame_box.empty()) return settings.frame_box;
  Box3 b = particle_bounds(s);
  if (settings.frame_meshes || b.empty()) b.expand(mesh_bounds(s));
  if (b.empty()) {
    b.min = Eigen::Vector3d::Constant(-5e-3);
    b.max = Eigen::Vector3d::Constant(5e-3);
  }
  return b;
}

namespace {

Eigen::Vector3d box_corner(const Box3& b, int k) {
  return {(k & 1) ? b.max.x() : b.min.x(), (k & 2) ? b.max.y() : b.min.y(), (k & 4) ? b.max.z() : b.min.z()};
}

// View direction (eye -> target, unit) and up of a preset.
void preset_axes(CameraPreset preset, Eigen::Vector3d& forward, Eigen::Vector3d& up) {
  up = Eigen::Vector3d::UnitZ();
  switch (preset) {
    case CameraPreset::kSide:
    case CameraPreset::kFollow: forward = Eigen::Vector3d::UnitY(); break;
    case CameraPreset::kEnd: forward = -Eigen::Vector3d::UnitX(); break;
    case CameraPreset::kIso: forward = Eigen::Vector3d(-1.0, 1.0, -1.0).normalized(); break;
    case CameraPreset::kFree: forward = Eigen::Vector3d::UnitY(); break;
  }
}

// Distance along -forward from the look-at point `c` at which every corner of `box` fits the view with `margin`
// left. A corner at lateral offsets (x, y) and depth offset z from c (z > 0 = farther) is seen from distance d at
// depth d + z, so it fits when |x| <= (d + z) tan_h and |y| <= (d + z) tan_v.
double fit_distance(const Box3& box, const Eigen::Vector3d& c, const Eigen::Vector3d& forward,
                    const Eigen::Vector3d& right, const Eigen::Vector3d& up, double tan_h, double tan_v) {
  double d = 0.0;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d o = box_corner(box, k) - c;
    const double z = o.dot(forward);
    d = std::max(d, std::abs(o.dot(right)) / tan_h - z);
    d = std::max(d, std::abs(o.dot(up)) / tan_v - z);
  }
  // Never put the eye inside the box: keep it at least the box's half diagonal plus 1 % away.
  return std::max(d, 0.5 * box.extent().norm() * 1.01 + 1e-6);
}

// Look-at point and distance that frame `box` tightly: perspective makes the far side of the box look smaller,
// so centring on the box's centre leaves the image lopsided. A few rounds shift the look-at point sideways to
// centre the box's projected extent, then refit the distance.
void frame_box(const Box3& box, const Eigen::Vector3d& forward, const Eigen::Vector3d& right,
               const Eigen::Vector3d& up, double tan_h, double tan_v, Eigen::Vector3d& c, double& d) {
  c = box.center();
  d = fit_distance(box, c, forward, right, up, tan_h, tan_v);
  for (int round = 0; round < 4; ++round) {
    const Eigen::Vector3d eye = c - d * forward;
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d o = box_corner(box, k) - eye;
      const double depth = o.dot(forward);
      x0 = std::min(x0, o.dot(right) / depth);
      x1 = std::max(x1, o.dot(right) / depth);
      y0 = std::min(y0, o.dot(up) / depth);
      y1 = std::max(y1, o.dot(up) / depth);
    }
    c += d * (0.5 * (x0 + x1) * right + 0.5 * (y0 + y1) * up);
    d = fit_distance(box, c, forward, right, up, tan_h, tan_v);
  }
}

}  // namespace

CameraView resolve_camera(const Snapshot& s, const RenderSettings& settings) {
  CameraView cam;
  cam.width = settings.width;
  cam.height = settings.height;
  cam.fov_y_deg = settings.fov_deg;
  const double tan_v = std::tan(0.5 * units::radians(settings.fov_deg));
  const double tan_h = tan_v * cam.aspect();
  if (settings.camera == CameraPreset::kFree) {
    cam.eye = settings.eye;
    cam.target = settings.target;
    const Eigen::Vector3d f = (cam.target - cam.eye).normalized();
    cam.up = (settings.up - settings.up.dot(f) * f).normalized();
  } else {
    Eigen::Vector3d forward, up;
    preset_axes(settings.camera, forward, up);
    const Eigen::Vector3d right = forward.cross(up).normalized();
    up = right.cross(forward);
    if (settings.camera == CameraPreset::kFollow) {
      Eigen::Vector3d focus;
      if (s.has_focus) {
        focus = s.focus.cast<double>();
      } else if (!s.meshes.empty() && !s.meshes.front().vertices.empty()) {
        Box3 b;
        for (const auto& v : s.meshes.front().vertices) b.expand(v.cast<double>());
        focus = b.center();
      } else {
        focus = framing_box(s, settings).center();
      }
      cam.target = focus;
      cam.eye = focus - forward * (0.5 * settings.follow_window_m / tan_v);
    } else {
      const Box3 box = framing_box(s, settings);
      const double keep = 1.0 - 2.0 * settings.frame_margin;
      double d = 0.0;
      frame_box(box, forward, right, up, tan_h * keep, tan_v * keep, cam.target, d);
      cam.eye = cam.target - forward * d;
    }
    cam.up = up;
  }
  // Clip planes around everything drawn (particles, meshes): depth range of the bounds' corners along the view.
  Box3 all = particle_bounds(s);
  all.expand(mesh_bounds(s));
  const Eigen::Vector3d f = cam.forward();
  double zmin = std::numeric_limits<double>::infinity(), zmax = 0.0;
  if (!all.empty()) {
    for (int k = 0; k < 8; ++k) {
      const double z = (box_corner(all, k) - cam.eye).dot(f);
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
  }
  const double reach = (cam.target - cam.eye).norm();
  cam.far_m = std::max(zmax, reach) * 1.05 + 1e-6;
  // 24-bit depth: keep far/near below ~1e4. Bounds behind or around the eye push near to that limit.
  cam.near_m = std::max(cam.far_m * 1e-4, 0.9 * std::min(zmin, reach));
  if (!(cam.near_m > 0.0) || !std::isfinite(cam.near_m)) cam.near_m = cam.far_m * 1e-4;
  return cam;
}

RenderSettings lock_framing(const RenderSettings& settings, const Snapshot& s) {
  RenderSettings out = settings;
  if (out.frame_box.empty() && settings.camera != CameraPreset::kFree && settings.camera != CameraPreset::kFollow)
    out.frame_box = framing_box(s, settings);
  if (out.cutaway && !out.has_cutaway_point) {
    out.cutaway_point = framing_box(s, settings).center();
    out.has_cutaway_point = true;
  }
  return out;
}

}  // namespace stalklab::render
