// armkit::view: the packing helpers, the execution's parsing (errors name file and line), the
// page's escaping, and a planned scenario's data (frames, carried objects, probe).

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "armkit/core/error.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "armkit/view/view.hpp"
#include "json.hpp"
#include "view_detail.hpp"

namespace armkit {
namespace {

using view_detail::Mesh;

std::vector<unsigned char> unbase64(const std::string& s) {
  static const std::string a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<unsigned char> out;
  unsigned v = 0;
  int bits = 0;
  for (char c : s) {
    if (c == '=') break;
    v = (v << 6) | static_cast<unsigned>(a.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((v >> bits) & 0xff));
    }
  }
  return out;
}

TEST(ViewPack, Base64KnownVectors) {
  EXPECT_EQ(view_detail::base64("", 0), "");
  EXPECT_EQ(view_detail::base64("f", 1), "Zg==");
  EXPECT_EQ(view_detail::base64("fo", 2), "Zm8=");
  EXPECT_EQ(view_detail::base64("foo", 3), "Zm9v");
  EXPECT_EQ(view_detail::base64("foobar", 6), "Zm9vYmFy");
}

// A sphere of `n` × `n` quads.
Mesh sphere_mesh(int n) {
  Mesh m;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const double th = M_PI * i / n, ph = 2 * M_PI * j / n;
      m.vertices.emplace_back(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                              std::cos(th));
    }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = a + 1, c = a + n + 1, d = c + 1;
      m.triangles.push_back({a, c, b});
      m.triangles.push_back({b, c, d});
    }
  return m;
}

TEST(ViewPack, DecimateKeepsSmallMeshesAndMeetsTheBudget) {
  const Mesh m = sphere_mesh(100);  // 20000 triangles
  EXPECT_EQ(view_detail::decimate(m, 30000).triangles.size(), m.triangles.size());
  const Mesh d = view_detail::decimate(m, 2000);
  EXPECT_LE(d.triangles.size(), 2000u);
  EXPECT_GE(d.triangles.size(), 500u);  // the finest grid that fits, not a coarse one
  for (const auto& v : d.vertices) EXPECT_NEAR(v.norm(), 1.0, 0.1);
}

TEST(ViewPack, QuantisedPositionsRoundTrip) {
  const Mesh m = sphere_mesh(8);
  const auto p = view_detail::pack_mesh(m);
  const auto bytes = unbase64(p["position_u16"].get<std::string>());
  ASSERT_EQ(bytes.size(), m.vertices.size() * 6);
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    for (int a = 0; a < 3; ++a) {
      const std::size_t at = 6 * v + 2 * static_cast<std::size_t>(a);
      const unsigned q = bytes[at] | (unsigned{bytes[at + 1]} << 8);
      const double x = p["min"][static_cast<std::size_t>(a)].get<double>() +
                       q * p["step"][static_cast<std::size_t>(a)].get<double>();
      EXPECT_NEAR(x, m.vertices[v][a], 2e-4);
    }
  EXPECT_EQ(unbase64(p["index_u16"].get<std::string>()).size(), m.triangles.size() * 6);
}

ViewExecution report(const std::string& log) {
  return {R"({"format": "armkit_execution", "places": [{"object": "a", "time_s": 1.5,
              "error_mm": 0.25}]})",
          "run.json", log, "run.csv"};
}

TEST(ViewExecution, ParsesTheLogAndThePlaces) {
  const std::string log =
      "t,phase,ref_j1,meas_j1,actual_j1,cmd_j1,ee_error_mm\n0,hold,0.5,0.4,0.45,0.5,1.5\n"
      "0.002,transit,0.6,0.5,0.55,0.6,2\n";
  const auto j = view_detail::execution_json(report(log), {"j1"});
  EXPECT_EQ(j["log"]["count"], 2);
  EXPECT_EQ(j["places"][0]["error_mm"], 0.25);
  const auto err = unbase64(j["log"]["error_f32"].get<std::string>());
  ASSERT_EQ(err.size(), 8u);
  float e0 = 0;
  std::memcpy(&e0, err.data(), 4);
  EXPECT_NEAR(e0, 0.05, 1e-6);  // reference − actual
}

TEST(ViewExecution, BadInputNamesFileAndLine) {
  try {
    view_detail::execution_json(report("t,phase,ref_x\n"), {"j1"});
    FAIL() << "no error";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("run.csv:1"), std::string::npos) << e.what();
  }
  try {
    view_detail::execution_json(
        report("t,phase,ref_j1,meas_j1,actual_j1,cmd_j1,ee_error_mm\n0,hold,1,1,1,1,0\n"
               "0.1,hold,nan?,1,1,1,0\n"),
        {"j1"});
    FAIL() << "no error";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("run.csv:3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ref_j1"), std::string::npos) << e.what();
  }
  ViewExecution other = report("");
  other.report_json = R"({"format": "armkit_plan"})";
  EXPECT_THROW(view_detail::execution_json(other, {"j1"}), ParseError);
  other.report_json = R"({"format": "armkit_execution", "places": [{"time_s": "soon"}]})";
  EXPECT_THROW(view_detail::execution_json(other, {"j1"}), ParseError);
}

TEST(ViewPage, DataCannotEndItsScriptElement) {
  const std::string page = page_html("a < b", R"({"s": "</script><b>"})", "var x = 1;");
  EXPECT_EQ(page.find("</script><b>"), std::string::npos);
  EXPECT_NE(page.find("<\\/script><b>"), std::string::npos);
  EXPECT_NE(page.find("<title>a &lt; b</title>"), std::string::npos);
  EXPECT_THROW(page_html("t", "{}", "var s = '</script>';"), InvalidArgument);
}

// The shipped pick-and-place: one frame per 1/30 s, every object carried from its grasp to its
// place target, the probe on the robot.
TEST(ViewData, CarriesTheObjectsToTheirPlaces) {
  const auto file = data_dir() / "scenarios" / "mega6" / "pick_place.yaml";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "skipped: " << file << " not found";
  const Scenario s = load_scenario(file);
  Plan plan = plan_scenario(s, {});
  ASSERT_TRUE(plan.success);
  ViewSettings vs;
  vs.scenario_file = file;
  const auto j = nlohmann::json::parse(view_data_json(plan, nullptr, vs));
  const double T = j["duration"].get<double>();
  EXPECT_NEAR(T, plan.motion_s, 1e-9);
  const auto frames = j["frames"]["count"].get<std::size_t>();
  EXPECT_EQ(frames, static_cast<std::size_t>(std::ceil(T * 30 - 1e-9)) + 1);
  const auto bytes = unbase64(j["frames"]["poses_f32"].get<std::string>());
  const std::size_t tracks = j["tracks"].size();
  ASSERT_EQ(bytes.size(), frames * tracks * 7 * 4);
  auto pose = [&](std::size_t frame, std::size_t track, int k) {
    float v = 0;
    std::memcpy(&v, bytes.data() + ((frame * tracks + track) * 7 + static_cast<std::size_t>(k)) * 4,
                4);
    return static_cast<double>(v);
  };
  for (const auto& task : s.tasks) {
    std::size_t t = tracks;
    for (std::size_t k = 0; k < tracks; ++k)
      if (j["tracks"][k]["name"] == task.object) t = k;
    ASSERT_LT(t, tracks) << task.object;
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(pose(frames - 1, t, a), task.place.xyz[a], 0.004) << task.object << " axis " << a;
  }
  ASSERT_TRUE(j.contains("probe"));
  EXPECT_EQ(j["tracks"][j["probe"]["track"].get<std::size_t>()]["kind"], "link");
}

// The UR5's Collada visuals lie where its STL collision meshes are: per link, the visual mesh's
// bounds (through its visual origin) against the bounds of the link's collision spheres. A
// Collada reader that turns the files' axes (or a viewer that turns them twice) fails here.
TEST(ViewData, ColladaVisualsMatchTheCollisionMeshes) {
  const auto shared = std::filesystem::path(ARMKIT_TEST_SHARED_DIR);
  const auto urdf = shared / "robots" / "ur5" / "ur5.urdf";
  if (!std::filesystem::exists(urdf)) GTEST_SKIP() << "skipped: " << urdf << " not found";
  Plan plan;
  plan.source = "ur5 in code";
  plan.robot_file = urdf.string();
  plan.base_link = "base_link";
  plan.tip_link = "tool0";
  plan.joint_names = {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                      "wrist_1_joint",      "wrist_2_joint",       "wrist_3_joint"};
  plan.success = true;
  PlanSegment seg;
  VecX q(6);
  q << 0, -1.57, 1.57, -1.57, -1.57, 0;
  MatX c = MatX::Zero(6, 4);
  c.col(0) = q;
  seg.trajectory = CubicTrajectory(plan.joint_names, (VecX(2) << 0, 1).finished(), c);
  plan.segments.push_back(seg);
  plan.limits.velocity = VecX::Ones(6);
  plan.limits.acceleration = VecX::Ones(6);
  ViewSettings vs;
  vs.triangle_budget = 1000000;
  const auto j = nlohmann::json::parse(view_data_json(plan, nullptr, vs));
  int checked = 0;
  for (const auto& t : j["tracks"]) {
    if (t["kind"] != "link" || t["spheres"].empty() || t["shapes"].size() != 1 ||
        !t["shapes"][0].contains("mesh"))
      continue;
    const auto& shape = t["shapes"][0];
    const auto& m = j["meshes"][shape["mesh"].get<std::size_t>()];
    const auto& p = shape["pose"];
    const Eigen::Quaterniond rot(p[6].get<double>(), p[3].get<double>(), p[4].get<double>(),
                                 p[5].get<double>());
    const Vec3 off(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    const auto bytes = unbase64(m["position_u16"].get<std::string>());
    Vec3 vlo = Vec3::Constant(1e9), vhi = Vec3::Constant(-1e9);
    for (std::size_t v = 0; v + 6 <= bytes.size(); v += 6) {
      Vec3 x;
      for (std::size_t a = 0; a < 3; ++a)
        x[static_cast<Eigen::Index>(a)] =
            m["min"][a].get<double>() +
            (bytes[v + 2 * a] | (unsigned{bytes[v + 2 * a + 1]} << 8)) * m["step"][a].get<double>();
      const Vec3 y = rot * x + off;
      vlo = vlo.cwiseMin(y);
      vhi = vhi.cwiseMax(y);
    }
    Vec3 slo = Vec3::Constant(1e9), shi = Vec3::Constant(-1e9);
    for (const auto& sp : t["spheres"]) {
      const Vec3 cs(sp[0].get<double>(), sp[1].get<double>(), sp[2].get<double>());
      slo = slo.cwiseMin(cs - Vec3::Constant(sp[3].get<double>()));
      shi = shi.cwiseMax(cs + Vec3::Constant(sp[3].get<double>()));
    }
    // The spheres contain the collision mesh, which is about the visual: the visual's bounds lie
    // within the spheres' (1 cm of slack) and fill most of them along each axis.
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(vlo[a], slo[a] - 0.01) << t["name"] << " axis " << a;
      EXPECT_LE(vhi[a], shi[a] + 0.01) << t["name"] << " axis " << a;
      EXPECT_GE(vhi[a] - vlo[a], 0.5 * (shi[a] - slo[a]) - 0.02) << t["name"] << " axis " << a;
    }
    ++checked;
  }
  EXPECT_GE(checked, 5);
}

}  // namespace
}  // namespace armkit
