// The simulated stereo camera's pieces that need no FEM: the texture is fixed to the material
// points whatever the deformation, and the lighting is a function of seed and time.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tissuetrack/sim/rasteriser.hpp"
#include "tissuetrack/sim/stereo_sim_source.hpp"

namespace tt::sim {
namespace {

frame::CameraIntrinsics camera() {
  frame::CameraIntrinsics k;
  k.width_px = 320;
  k.height_px = 240;
  k.fx_px = k.fy_px = 300.0;
  k.cx_px = 159.5;
  k.cy_px = 119.5;
  return k;
}

Rasteriser make(const frame::CameraIntrinsics& k) {
  Rasteriser r;
  const cv::Mat tex(8, 8, CV_8UC1, cv::Scalar(128));
  r.configure(k, tex, cv::Matx33d::eye(), Eigen::Vector3f(0.1f, 0.1f, 0.1f), 0.005f);
  return r;
}

// Far away, looking at the sheet: the table stays behind everything drawn.
Eigen::Isometry3d camera_above() {
  Eigen::Isometry3d T_board_camera = Eigen::Isometry3d::Identity();
  T_board_camera.translation() = Eigen::Vector3d(0.0, 0.0, -1.0);
  return T_board_camera.inverse();
}

// A 40 x 40 mm grid patch, rest coordinates in the plane z = 0 of its own frame, and a placement of
// it in the camera frame, flat or deformed (a bump, a shear and a stretch: not a rigid motion).
struct Patch {
  static constexpr int kN = 41;
  std::vector<Eigen::Vector3f> rest;
  std::vector<std::array<std::int32_t, 3>> triangles;
  Patch() {
    for (int j = 0; j < kN; ++j) {
      for (int i = 0; i < kN; ++i) rest.emplace_back(-0.02f + 0.001f * i, -0.02f + 0.001f * j, 0.0f);
    }
    for (int j = 0; j + 1 < kN; ++j) {
      for (int i = 0; i + 1 < kN; ++i) {
        const std::int32_t a = j * kN + i;
        triangles.push_back({a, a + 1, a + kN + 1});
        triangles.push_back({a, a + kN + 1, a + kN});
      }
    }
  }
  [[nodiscard]] static Eigen::Vector3f place(const Eigen::Vector3f& p, bool deformed) {
    if (!deformed) return {p.x(), p.y(), 0.08f};
    const float r2 = (p.x() * p.x() + p.y() * p.y()) / (0.012f * 0.012f);
    return {1.1f * p.x() + 0.15f * p.y() + 0.002f, p.y() + 0.003f * std::sin(p.x() / 0.008f),
            0.08f - 0.008f * std::exp(-r2)};
  }
};

void render(Rasteriser& r, const Patch& patch, bool deformed, const SurfaceTexture& texture, const Lighting& light) {
  std::vector<Eigen::Vector3f> v;
  for (const auto& p : patch.rest) v.push_back(Patch::place(p, deformed));
  std::vector<Eigen::Vector3f> n(v.size(), Eigen::Vector3f::Zero());
  for (const auto& t : patch.triangles) {
    const Eigen::Vector3f fn = (v[static_cast<std::size_t>(t[1])] - v[static_cast<std::size_t>(t[0])])
                                   .cross(v[static_cast<std::size_t>(t[2])] - v[static_cast<std::size_t>(t[0])]);
    for (const auto i : t) n[static_cast<std::size_t>(i)] += fn;
  }
  for (auto& x : n) x.normalize();
  r.set_lighting(light);
  r.begin(camera_above());
  MeshView mesh{v, n, patch.triangles, Eigen::Vector3f(1, 1, 1), 0.0f};
  mesh.material_m = patch.rest;
  mesh.texture = &texture;
  r.draw(mesh);
  r.finish();
}

// Encodes the rest coordinates into the colour: 20 mm per 255 levels around the patch centre.
class CoordinateTexture final : public SurfaceTexture {
 public:
  [[nodiscard]] Eigen::Vector3f albedo(const Eigen::Vector3f& m) const noexcept override {
    return {(m.x() + 0.02f) / 0.04f, (m.y() + 0.02f) / 0.04f, 0.5f};
  }
};

Lighting unlit() {
  Lighting l;
  l.head_light = false;
  l.shading = false;
  return l;
}

std::array<int, 2> project(const frame::CameraIntrinsics& k, const Eigen::Vector3f& p) {
  return {static_cast<int>(std::lround(k.fx_px * p.x() / p.z() + k.cx_px)),
          static_cast<int>(std::lround(k.fy_px * p.y() / p.z() + k.cy_px))};
}

TEST(StereoTexture, TheMaterialPointUnderEachPixelIsTheOneTheDeformationBroughtThere) {
  const auto k = camera();
  Rasteriser r = make(k);
  const Patch patch;
  render(r, patch, true, CoordinateTexture(), unlit());
  // At the pixel where a vertex of the deformed patch projects, the decoded rest coordinates are
  // that vertex's, within the colour quantisation (0.16 mm) and half a pixel of motion (~0.15 mm).
  int checked = 0;
  for (int j = 3; j < Patch::kN - 3; j += 2) {
    for (int i = 3; i < Patch::kN - 3; i += 2) {
      const Eigen::Vector3f& m = patch.rest[static_cast<std::size_t>(j * Patch::kN + i)];
      const auto px = project(k, Patch::place(m, true));
      const std::size_t at = 3 * static_cast<std::size_t>(px[1] * k.width_px + px[0]);
      const double mx = r.bgr()[at] / 255.0 * 0.04 - 0.02;
      const double my = r.bgr()[at + 1] / 255.0 * 0.04 - 0.02;
      ASSERT_NEAR(mx, m.x(), 6e-4) << i << "," << j;
      ASSERT_NEAR(my, m.y(), 6e-4) << i << "," << j;
      ++checked;
    }
  }
  EXPECT_GT(checked, 200);
}

TEST(StereoTexture, SameMaterialPointSameColourAfterDeformation) {
  const auto k = camera();
  const TissueTexture texture(Eigen::Vector3f(0.4f, 0.45f, 0.8f));
  Rasteriser flat = make(k);
  render(flat, Patch(), false, texture, unlit());
  const std::vector<std::uint8_t> before(flat.bgr().begin(), flat.bgr().end());
  Rasteriser bent = make(k);
  const Patch patch;
  render(bent, patch, true, texture, unlit());
  // Colours of the same material points (vertices) before and after: equal up to the texture's
  // change within the sub-pixel offset; colours of points 3 mm apart are not.
  double same = 0.0;
  double other = 0.0;
  int n = 0;
  for (int j = 4; j < Patch::kN - 4; ++j) {
    for (int i = 4; i < Patch::kN - 4; ++i) {
      const Eigen::Vector3f& m = patch.rest[static_cast<std::size_t>(j * Patch::kN + i)];
      const Eigen::Vector3f& m3 = patch.rest[static_cast<std::size_t>(j * Patch::kN + i + 3)];
      const auto a = project(k, Patch::place(m, false));
      const auto b = project(k, Patch::place(m, true));
      const auto c = project(k, Patch::place(m3, true));
      const auto grey = [&](const std::uint8_t* img, const std::array<int, 2>& p) {
        const std::size_t at = 3 * static_cast<std::size_t>(p[1] * k.width_px + p[0]);
        return (img[at] + img[at + 1] + img[at + 2]) / 3.0;
      };
      same += std::abs(grey(before.data(), a) - grey(bent.bgr().data(), b));
      other += std::abs(grey(before.data(), a) - grey(bent.bgr().data(), c));
      ++n;
    }
  }
  same /= n;
  other /= n;
  EXPECT_LT(same, 0.35 * other) << "mean |difference| same point " << same << ", 3 mm apart " << other;
  EXPECT_GT(other, 8.0);  // the texture has contrast at that scale
  // The texture itself is a function of the material point only.
  const Eigen::Vector3f m(0.0123f, -0.004f, 0.02f);
  EXPECT_EQ(texture.albedo(m), texture.albedo(m));
  EXPECT_NE(texture.albedo(m), texture.albedo(m + Eigen::Vector3f(0.002f, 0.0f, 0.0f)));
}

TEST(StereoLighting, DeterministicPerSeedDifferentAcrossSeedsAndChangingOverTime) {
  for (const double t : {0.0, 1.3, 4.0}) {
    const Lighting a = lighting_at(7, t, 0.005);
    const Lighting b = lighting_at(7, t, 0.005);
    EXPECT_EQ(a.gain, b.gain);
    EXPECT_EQ(a.offset, b.offset);
    EXPECT_EQ(a.spot_axis_cam, b.spot_axis_cam);
    const Lighting c = lighting_at(8, t, 0.005);
    EXPECT_GT(std::abs(a.gain - c.gain) + std::abs(a.offset - c.offset) + (a.spot_axis_cam - c.spot_axis_cam).norm(), 1e-3)
        << t;
    EXPECT_GE(a.gain, 0.8f);
    EXPECT_LE(a.gain, 1.2f);
    EXPECT_LE(std::abs(a.offset), 12.0f);
    EXPECT_LT(std::acos(a.spot_axis_cam.z()), 0.22f);  // within ~12 deg of the optical axis
    EXPECT_FALSE(a.head_light);
  }
  // Over seconds the light changes, smoothly from frame to frame.
  const Lighting t0 = lighting_at(7, 0.0, 0.005);
  const Lighting t1 = lighting_at(7, 1.0 / 30.0, 0.005);
  const Lighting t2 = lighting_at(7, 2.0, 0.005);
  EXPECT_LT(std::abs(t1.gain - t0.gain), 0.05f);
  EXPECT_GT(std::abs(t2.gain - t0.gain) + (t2.spot_axis_cam - t0.spot_axis_cam).norm(), 0.02f);

  // Rendered: the same seed gives the same image byte for byte, another seed another image.
  const auto k = camera();
  const TissueTexture texture(Eigen::Vector3f(0.4f, 0.45f, 0.8f));
  const auto image = [&](std::uint64_t seed) {
    Rasteriser r = make(k);
    render(r, Patch(), true, texture, lighting_at(seed, 1.0, 0.005));
    return std::vector<std::uint8_t>(r.bgr().begin(), r.bgr().end());
  };
  EXPECT_EQ(image(3), image(3));
  const auto a = image(3);
  const auto b = image(4);
  double diff = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) diff += std::abs(static_cast<int>(a[i]) - static_cast<int>(b[i]));
  EXPECT_GT(diff / static_cast<double>(a.size()), 2.0);
}

}  // namespace
}  // namespace tt::sim
