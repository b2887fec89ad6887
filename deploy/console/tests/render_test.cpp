// The console's frames drawn without a window: every text inside the window at every supported
// size, the bar in the level's colour, the banner never in one, the camera image when given.
#include "tissuetrack/console/render.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace tt::console {
namespace {

// A 20x20 grid patch pressed 11 mm in the middle.
struct Patch {
  std::vector<float> rest, pos, disp;
  std::vector<std::uint32_t> tris;
  Patch() {
    const int n = 20;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const float x = 0.08F * (static_cast<float>(i) / (n - 1) - 0.5F), y = 0.08F * (static_cast<float>(j) / (n - 1) - 0.5F);
        const float dz = -0.011F * std::exp(-(x * x + y * y) / (2.0F * 0.015F * 0.015F));
        rest.insert(rest.end(), {x, y, 0.0F});
        pos.insert(pos.end(), {x, y, dz});
        disp.push_back(std::fabs(dz));
      }
    }
    for (int j = 0; j + 1 < n; ++j) {
      for (int i = 0; i + 1 < n; ++i) {
        const auto a = static_cast<std::uint32_t>(j * n + i), b = a + 1, c = a + n, d = c + 1;
        tris.insert(tris.end(), {a, b, d, a, d, c});
      }
    }
  }
};

ConsoleInput fresh_input(const Patch& p, int level, const ForceHistory& history) {
  ConsoleInput in;
  in.level.stale = false;
  in.level.level = level;
  in.have_force = true;
  in.force_n = 0.21F;
  in.confidence = 0.87F;
  in.thresholds = LevelThresholds{0.04, 0.14, 0.28};
  in.history = &history;
  in.now_ns = 10'000'000'000;
  in.node_name = "tissuetrack-node";
  in.health_state = "DEGRADED";
  in.health_reason = "FEM unsettled for 14 frames; 3 frames dropped in the last second; no camera pose";
  in.latency_ms = 23.4;
  in.positions_m = p.pos;
  in.displacement_m = p.disp;
  in.surface_stale = false;
  DisplacementScale s;
  s.observe(0.011);
  in.scale_max_m = s.max_m();
  in.scale_tick_m = s.tick_m();
  return in;
}

cv::Scalar mean_in(const cv::Mat& img, cv::Rect r) {
  const int m = std::max(1, std::min(r.width, r.height) / 4);  // inside the frame line
  return cv::mean(img(cv::Rect(r.x + m, r.y + m, r.width - 2 * m, r.height - 2 * m)));
}

double distance(const cv::Scalar& a, const cv::Scalar& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

// The patch's model loaded, no force history.
class ConsoleRender : public ::testing::Test {
 protected:
  ConsoleRender() { surface.set_model(p.rest, p.tris); }
  const Patch p;
  SurfaceRenderer surface;
  const ForceHistory h;
};

class ConsoleRenderAtSize : public ::testing::TestWithParam<cv::Size> {};

TEST_P(ConsoleRenderAtSize, EveryTextLiesInsideTheWindowAndNoneOverlaps) {
  const Patch p;
  SurfaceRenderer surface;
  surface.set_model(p.rest, p.tris);
  ForceHistory h;
  for (int i = 0; i < 100; ++i) h.add(i * 100'000'000LL, 0.003F * static_cast<float>(i), 2);
  for (const bool stale : {false, true}) {
    ConsoleInput in = fresh_input(p, 3, h);
    in.level.stale = stale;
    if (stale) in.thresholds.reset();  // the strip's longer label
    in.level.stale_reason = "liveliness lost: the node's FEM has produced no good step for longer than the lease";
    const RenderedFrame f = render_console(GetParam(), surface, in);
    ASSERT_EQ(f.image.size(), GetParam());
    const cv::Rect window{0, 0, GetParam().width, GetParam().height};
    std::vector<const ElementBox*> texts;
    for (const auto& b : f.boxes) {
      EXPECT_EQ(b.rect & window, b.rect) << b.name << " at " << GetParam();
      if (!b.text) continue;
      EXPECT_GT(b.rect.area(), 0) << b.name;
      EXPECT_FALSE(b.content.ends_with("...")) << b.name << " cut at " << GetParam() << ": " << b.content;
      texts.push_back(&b);
    }
    for (std::size_t i = 0; i < texts.size(); ++i) {
      for (std::size_t j = i + 1; j < texts.size(); ++j) {
        EXPECT_EQ((texts[i]->rect & texts[j]->rect).area(), 0) << texts[i]->name << " overlaps " << texts[j]->name;
      }
    }
    const ElementBox* health = f.find("health");
    ASSERT_NE(health, nullptr);
    EXPECT_EQ(health->content, "node tissuetrack-node: DEGRADED - " + in.health_reason);  // whole, not cut
    if (!stale) continue;
    ASSERT_NE(f.find("banner"), nullptr);
    EXPECT_NE(f.find("banner_reason")->content.find("lease"), std::string::npos);
  }
}

INSTANTIATE_TEST_SUITE_P(WindowSizes, ConsoleRenderAtSize,
                         ::testing::Values(cv::Size(640, 480), cv::Size(800, 600), cv::Size(1280, 720),
                                           cv::Size(1920, 1080), cv::Size(1024, 1024)));

TEST_F(ConsoleRender, TheBarShowsTheCurrentLevelInItsColour) {
  for (int level = 1; level <= 4; ++level) {
    const RenderedFrame f = render_console({1280, 720}, surface, fresh_input(p, level, h));
    const ElementBox* current = f.find("bar_current");
    ASSERT_NE(current, nullptr);
    EXPECT_LT(distance(mean_in(f.image, current->rect), level_colour(level)), 8.0) << level;
    EXPECT_EQ(f.find("banner"), nullptr);
    EXPECT_EQ(f.find("level")->content, level == 1 ? "RISK FREE" : level == 2 ? "MINIMAL RISK" : level == 3 ? "POTENTIAL RISK" : "RISK");
  }
}

TEST_F(ConsoleRender, UnknownAndStaleShowABannerInNoLevelColourAndNoLevelOnTheBar) {
  ConsoleInput unknown = fresh_input(p, 0, h);
  unknown.level.level_reason = "no label model";
  ConsoleInput stale = fresh_input(p, 4, h);
  stale.level.stale = true;
  stale.level.stale_reason = "deadline missed";
  for (const auto* in : {&unknown, &stale}) {
    const RenderedFrame f = render_console({640, 480}, surface, *in);
    const ElementBox* banner = f.find("banner");
    ASSERT_NE(banner, nullptr);
    EXPECT_EQ(banner->rect.width, 640 - 2 * (banner->rect.x));  // full width inside the border
    EXPECT_EQ(f.find("bar_current"), nullptr);
    const cv::Scalar colour = cv::mean(f.image(cv::Rect(banner->rect.x, banner->rect.y, 4, banner->rect.height)));
    for (int level = 1; level <= 4; ++level) EXPECT_GT(distance(colour, level_colour(level)), 80.0) << level;
    EXPECT_EQ(f.find("banner_reason")->content, in == &unknown ? "no label model" : "deadline missed");
    EXPECT_EQ(f.find("force")->content, in == &unknown ? "0.21 N" : "- N");  // an old force is not shown as current
  }
}

TEST_F(ConsoleRender, TheCameraImageIsTheViewWithTheSurfaceBesideIt) {
  ConsoleInput in = fresh_input(p, 2, h);
  in.camera = cv::Mat(120, 160, CV_8UC3, cv::Scalar(200, 40, 160));
  const RenderedFrame f = render_console({1280, 720}, surface, in);
  const ElementBox* camera = f.find("camera");
  ASSERT_NE(camera, nullptr);
  EXPECT_LT(distance(cv::mean(f.image(cv::Rect(camera->rect.x + camera->rect.width - 40, camera->rect.y + 10, 30, 30))),
                     cv::Scalar(200, 40, 160)),
            3.0);
  ASSERT_NE(f.find("surface"), nullptr);
  EXPECT_LT(f.find("surface")->rect.area(), camera->rect.area());
  in.camera_view = false;  // the 'v' key: the shaded surface fills the view
  EXPECT_EQ(render_console({1280, 720}, surface, in).find("camera"), nullptr);
}

// A 160x120 camera 0.3 m above the patch looking down (180 degrees about x), fx = fy = 200 px.
CameraProjection camera_above() {
  CameraProjection c;
  c.image_size = {160, 120};
  c.camera_matrix = cv::Matx33d(200, 0, 80, 0, 200, 60, 0, 0, 1);
  c.T_camera_model = cv::Affine3d(cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1), cv::Vec3d(0, 0, 0.3));
  c.max_view_radius2 = max_view_radius2(c);
  return c;
}

// The indenter upright with its tip at (0.02, 0, 0) of the model.
ToolView upright_tool() {
  ToolView t;
  t.T_model_tool = cv::Affine3d(cv::Matx33d::eye(), cv::Vec3d(0.02, 0.0, 0.0));
  t.tip_radius_m = 0.0075;
  t.edge_radius_m = 0.003;
  t.head_length_m = 0.03;
  t.shaft_radius_m = 0.003;
  t.shaft_length_m = 0.15;
  t.frame_seq = 42;
  return t;
}

bool steel_grey(const cv::Scalar& c) {
  const double hi = std::max({c[0], c[1], c[2]}), lo = std::min({c[0], c[1], c[2]});
  return hi - lo < 40.0 && (c[0] + c[1] + c[2]) / 3.0 > 60.0;
}

TEST_F(ConsoleRender, TheToolIsDrawnOverTheCameraImageWhereItsPoseIs) {
  ConsoleInput in = fresh_input(p, 2, h);
  in.camera = cv::Mat(120, 160, CV_8UC3, cv::Scalar(200, 40, 160));
  in.projection = camera_above();
  in.tool_on_camera = upright_tool();
  for (const bool colours : {true, false}) {  // the 'o' key turns the displacement colours off, not the tool
    in.colour_displacement = colours;
    const RenderedFrame f = render_console({1280, 720}, surface, in);
    const ElementBox* camera = f.find("camera");
    const ElementBox* tool = f.find("tool_on_camera");
    ASSERT_NE(camera, nullptr);
    ASSERT_NE(tool, nullptr) << "colours " << colours;
    EXPECT_EQ(tool->content, "frame 42");
    // Its axis just above the head, (0.02, 0, 0.032) of the model: 0.268 m from the camera.
    const double s = camera->rect.width / 160.0;
    const cv::Point axis{camera->rect.x + static_cast<int>(std::lround((80.0 + 200.0 * 0.02 / 0.268) * s)),
                         camera->rect.y + static_cast<int>(std::lround(60.0 * s))};
    EXPECT_TRUE(tool->rect.contains(axis)) << tool->rect << " " << axis;
    EXPECT_TRUE(steel_grey(cv::mean(f.image(cv::Rect(axis.x - 2, axis.y - 2, 5, 5))))) << cv::mean(f.image(cv::Rect(axis.x - 2, axis.y - 2, 5, 5)));
    // Its footprint: the 15 mm head is about 11 image px across; 20 mm beside the axis it is not there.
    const cv::Point beside{axis.x, axis.y + static_cast<int>(std::lround(200.0 * 0.02 / 0.3 * s))};
    EXPECT_FALSE(steel_grey(cv::mean(f.image(cv::Rect(beside.x - 2, beside.y - 2, 5, 5)))));
    // Nothing of it left of the head's edge (x = 0.0125 m, u about 88): the shaft leans away, to the
    // right, in perspective towards the camera's side.
    EXPECT_GE(tool->rect.x, camera->rect.x + static_cast<int>(86.0 * s));
  }
  in.tool_on_camera.reset();  // no pose, or one that is not valid: no tool
  const RenderedFrame none = render_console({1280, 720}, surface, in);
  EXPECT_EQ(none.find("tool_on_camera"), nullptr);
}

TEST_F(ConsoleRender, TheToolIsInTheShadedViewWithoutAnImage) {
  ConsoleInput in = fresh_input(p, 2, h);
  in.tool_in_view = upright_tool();
  in.tool_in_view->T_model_tool = cv::Affine3d(cv::Matx33d::eye(), cv::Vec3d(0.0, 0.0, -0.011));  // in the dent
  const RenderedFrame f = render_console({1280, 720}, surface, in);
  const ElementBox* tool = f.find("tool");
  const ElementBox* view = f.find("surface");
  ASSERT_NE(tool, nullptr);
  ASSERT_NE(view, nullptr);
  EXPECT_EQ(tool->rect & view->rect, tool->rect);
  EXPECT_GT(tool->rect.area(), 400);
  in.tool_in_view.reset();
  EXPECT_EQ(render_console({1280, 720}, surface, in).find("tool"), nullptr);
}

TEST_F(ConsoleRender, TheLegendNamesTheScaleInMillimetres) {
  const RenderedFrame f = render_console({1280, 720}, surface, fresh_input(p, 2, h));
  ASSERT_NE(f.find("legend"), nullptr);
  EXPECT_EQ(f.find("legend")->content, "displacement 0 - 12 mm (marks every 2 mm)");
  // The deepest point is near the top of the viridis map (yellow), not beyond it.
  const cv::Rect s = f.find("surface")->rect;
  cv::Mat bright;
  cv::inRange(f.image(s), cv::Scalar(0, 150, 150), cv::Scalar(120, 255, 255), bright);
  EXPECT_GT(cv::countNonZero(bright), 0);
}

TEST_F(ConsoleRender, AlarmBorderInTheLevelColour) {
  ConsoleInput in = fresh_input(p, 4, h);
  in.border_level = 4;
  const RenderedFrame f = render_console({800, 600}, surface, in);
  EXPECT_LT(distance(cv::mean(f.image(cv::Rect(0, 0, 800, 3))), level_colour(4)), 2.0);
  EXPECT_LT(distance(cv::mean(f.image(cv::Rect(0, 300, 3, 100))), level_colour(4)), 2.0);
}

TEST(ConsoleSurface, TurnsToLookAlongThePress) {
  // A patch standing in the y-z plane, pressed along +x: seen from above it is nearly edge-on;
  // from the tool's side it fills the view.
  Patch p;
  for (std::size_t i = 0; i < p.rest.size(); i += 3) {
    const float x = p.rest[i], y = p.rest[i + 1], dz = p.pos[i + 2];
    p.rest[i] = 0.0F;
    p.rest[i + 1] = y;
    p.rest[i + 2] = x;
    p.pos[i] = -dz;
    p.pos[i + 1] = y;
    p.pos[i + 2] = x;
  }
  SurfaceRenderer surface;
  surface.set_model(p.rest, p.tris);
  const auto covered = [&] {
    cv::Mat img(400, 400, CV_8UC3, cv::Scalar(0, 0, 0));
    surface.draw(img, {0, 0, 400, 400}, p.pos, p.disp, 0.012, false);
    cv::Mat grey;
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
    return cv::countNonZero(grey);
  };
  const int from_above = covered();
  surface.aim_at_press(p.pos, p.disp);
  const int along_press = covered();
  EXPECT_GT(along_press, 2 * from_above) << from_above << " px from above, " << along_press << " px along the press";
  EXPECT_GT(along_press, 400 * 400 / 4);
}

}  // namespace
}  // namespace tt::console
