// Generates mega6's URDF and STL meshes from its sources: the DH table
// (robots/mega6/mega6.dh.yaml), the servo data (robots/mega6/servos.yaml) and the part layout
// below. Inertials come from the same parts: printed PLA at an effective density, plus the servos
// as solid boxes of their datasheet mass.
//
//   armkit_mega6gen --source-dir <repo> --out-dir <dir>
// writes <dir>/robots/mega6/mega6.urdf and <dir>/meshes/mega6/<link>.stl (ASCII STL).

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "armkit/model/load.hpp"
#include "armkit/model/servo.hpp"

namespace fs = std::filesystem;
using armkit::Mat3;
using armkit::Vec3;

namespace {

// Printed parts: 3 perimeters + 30% gyroid infill comes to about 0.8 g/cm³ of PLA (1.24 g/cm³
// solid).
constexpr double kPlaEffectiveDensity = 800.0;  // kg/m³
constexpr int kCylinderSegments = 32;

enum class Axis { kX, kY, kZ };

struct Part {
  bool cylinder = false;
  Vec3 center = Vec3::Zero();  // m, link frame
  Vec3 size = Vec3::Zero();    // box: edge lengths; cylinder: (radius, length, 0)
  Axis axis = Axis::kZ;        // cylinder axis
  double mass = -1.0;          // kg; < 0: PLA at kPlaEffectiveDensity
};

Part box(Vec3 c, Vec3 s, double mass = -1.0) {
  return {false, c, s, Axis::kZ, mass};
}
Part cyl(Vec3 c, double r, double len, Axis a) {
  return {true, c, Vec3(r, len, 0), a, -1.0};
}

double volume(const Part& p) {
  return p.cylinder ? std::numbers::pi * p.size.x() * p.size.x() * p.size.y()
                    : p.size.x() * p.size.y() * p.size.z();
}

// Inertia about the part's own centre, link axes.
Mat3 own_inertia(const Part& p, double m) {
  Mat3 I = Mat3::Zero();
  if (!p.cylinder) {
    const Vec3& s = p.size;
    I.diagonal() << m * (s.y() * s.y() + s.z() * s.z()) / 12,
        m * (s.x() * s.x() + s.z() * s.z()) / 12, m * (s.x() * s.x() + s.y() * s.y()) / 12;
    return I;
  }
  const double r = p.size.x(), h = p.size.y();
  const double axial = m * r * r / 2, radial = m * (3 * r * r + h * h) / 12;
  const int k = static_cast<int>(p.axis);
  for (int i = 0; i < 3; ++i) I(i, i) = i == k ? axial : radial;
  return I;
}

armkit::Inertial inertial_of(const std::vector<Part>& parts) {
  armkit::Inertial in;
  for (const auto& p : parts) {
    const double m = p.mass >= 0 ? p.mass : kPlaEffectiveDensity * volume(p);
    in.mass += m;
    in.com += m * p.center;
  }
  in.com /= in.mass;
  for (const auto& p : parts) {
    const double m = p.mass >= 0 ? p.mass : kPlaEffectiveDensity * volume(p);
    const Vec3 d = p.center - in.com;
    in.inertia += own_inertia(p, m) + m * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
  }
  return in;
}

struct Tri {
  Vec3 a, b, c;
};

void add_box(std::vector<Tri>& t, const Part& p) {
  const Vec3 h = p.size / 2;
  Vec3 v[8];
  for (int i = 0; i < 8; ++i)
    v[i] = p.center +
           Vec3((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
  const int f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : f) {
    t.push_back({v[q[0]], v[q[1]], v[q[2]]});
    t.push_back({v[q[0]], v[q[2]], v[q[3]]});
  }
}

void add_cylinder(std::vector<Tri>& t, const Part& p) {
  const int k = static_cast<int>(p.axis);
  auto point = [&](double ang, double h) {
    Vec3 local(p.size.x() * std::cos(ang), p.size.x() * std::sin(ang), h);
    Vec3 out;  // map local z onto the cylinder axis with a cyclic permutation (keeps handedness)
    out[(k + 1) % 3] = local.x();
    out[(k + 2) % 3] = local.y();
    out[k] = local.z();
    return Vec3(p.center + out);
  };
  const double h = p.size.y() / 2;
  Vec3 top = p.center, bottom = p.center;
  top[k] += h;
  bottom[k] -= h;
  for (int i = 0; i < kCylinderSegments; ++i) {
    const double a0 = 2 * std::numbers::pi * i / kCylinderSegments;
    const double a1 = 2 * std::numbers::pi * (i + 1) / kCylinderSegments;
    const Vec3 b0 = point(a0, -h), b1 = point(a1, -h), t0 = point(a0, h), t1 = point(a1, h);
    t.push_back({b0, b1, t1});
    t.push_back({b0, t1, t0});
    t.push_back({top, t0, t1});
    t.push_back({bottom, b1, b0});
  }
}

std::string stl(const std::string& name, const std::vector<Part>& parts) {
  std::vector<Tri> tris;
  for (const auto& p : parts) p.cylinder ? add_cylinder(tris, p) : add_box(tris, p);
  std::ostringstream o;
  char buf[160];
  o << "solid " << name << "\n";
  for (const auto& t : tris) {
    Vec3 n = (t.b - t.a).cross(t.c - t.a);
    n = n.norm() > 0 ? Vec3(n.normalized()) : Vec3::UnitZ();
    std::snprintf(buf, sizeof buf, "  facet normal %.6f %.6f %.6f\n    outer loop\n", n.x() + 0.0,
                  n.y() + 0.0, n.z() + 0.0);
    o << buf;
    for (const Vec3* v : {&t.a, &t.b, &t.c}) {
      std::snprintf(buf, sizeof buf, "      vertex %.6f %.6f %.6f\n", v->x() + 0.0, v->y() + 0.0,
                    v->z() + 0.0);
      o << buf;
    }
    o << "    endloop\n  endfacet\n";
  }
  o << "endsolid " << name << "\n";
  return o.str();
}

// The part layout, in each link's frame. With armkit's DH→URDF mapping, link i's frame sits on
// joint i's axis (z), and the next joint's frame is at Tz(d_i)·Tx(a_i)·Rx(α_i) of the DH row.
std::map<std::string, std::vector<Part>> layout(const armkit::ServoTable& servos) {
  auto servo_mass = [&](const std::string& joint) { return servos.find(joint)->servo.mass; };
  const double big = 0.175, small = 0.060;  // fallbacks are never used: the table names every joint
  (void)big, (void)small;
  std::map<std::string, std::vector<Part>> L;
  // Base: plate and housing around the base-yaw servo (DS3225MG, shaft up).
  L["base_link"] = {cyl({0, 0, 0.015}, 0.075, 0.030, Axis::kZ),
                    cyl({0, 0, 0.050}, 0.050, 0.040, Axis::kZ),
                    box({0, 0, 0.050}, {0.040, 0.020, 0.040}, servo_mass("base_yaw"))};
  // Turret: turntable, two side brackets, shoulder servo (DS51150, shaft on the shoulder axis).
  L["link_1"] = {cyl({0, 0, 0.0775}, 0.050, 0.015, Axis::kZ),
                 box({0, 0.038, 0.105}, {0.060, 0.008, 0.040}),
                 box({0, -0.038, 0.105}, {0.060, 0.008, 0.040}),
                 box({0, 0, 0.110}, {0.066, 0.030, 0.058}, servo_mass("shoulder"))};
  // Upper arm: two side plates along x to the elbow, elbow servo (DS51150) at its end.
  L["link_2"] = {box({0.085, 0, 0.034}, {0.210, 0.040, 0.006}),
                 box({0.085, 0, -0.034}, {0.210, 0.040, 0.006}),
                 box({0.150, 0, 0}, {0.066, 0.030, 0.058}, servo_mass("elbow"))};
  // Elbow block: bracket and the wrist-roll servo (DS3225MG, shaft along the forearm, −y here).
  L["link_3"] = {box({0, -0.025, 0}, {0.050, 0.050, 0.050}),
                 box({0, -0.060, 0}, {0.040, 0.040, 0.020}, servo_mass("wrist_roll"))};
  // Forearm tube to the wrist, wrist-pitch servo (DS3225MG, shaft along y here).
  L["link_4"] = {cyl({0, 0, 0.1075}, 0.022, 0.065, Axis::kZ),
                 box({0, 0, 0.160}, {0.040, 0.040, 0.020}, servo_mass("wrist_pitch"))};
  // Wrist bracket and the tool-roll servo (DS3225MG, shaft along the tool axis, −y here).
  L["link_5"] = {box({0, -0.010, 0}, {0.035, 0.020, 0.045}),
                 box({0, -0.030, 0}, {0.040, 0.020, 0.040}, servo_mass("tool_roll"))};
  // Tool-roll hub and flange disk.
  L["link_6"] = {cyl({0, 0, 0.0425}, 0.020, 0.015, Axis::kZ)};
  // Gripper: palm with its MG90S servo (13.4 g), two fingers; the TCP is between the fingertips.
  L["flange"] = {box({0, 0, 0.015}, {0.060, 0.030, 0.030}),
                 box({0, 0.021, 0.015}, {0.023, 0.012, 0.029}, 0.0134),
                 box({0.020, 0, 0.0575}, {0.008, 0.020, 0.055}),
                 box({-0.020, 0, 0.0575}, {0.008, 0.020, 0.055})};
  return L;
}

int run(const fs::path& src, const fs::path& out) {
  const fs::path robot_dir = src / "robots" / "mega6";
  armkit::LoadOptions opts;
  const armkit::RobotModelPtr dh = armkit::load_dh_yaml(robot_dir / "mega6.dh.yaml", opts);
  const armkit::ServoTable servos = armkit::load_servo_table(robot_dir / "servos.yaml");
  for (int ji : dh->position_joints())
    if (!servos.find(dh->joint(ji).name))
      throw armkit::Error("servos.yaml has no entry for joint '" + dh->joint(ji).name + "'");
  const auto parts = layout(servos);

  fs::create_directories(out / "robots" / "mega6");
  fs::create_directories(out / "meshes" / "mega6");
  fs::create_directories(out / "meshes" / "scenario");
  // Scenario props for the shipped scenarios (printed PLA parts too): an open bin 160 x 120 x 40 mm
  // with 3 mm walls, origin at the centre of its floor's underside, and a low two-board shelf
  // 100 x 160 mm, boards at 0 and 55 mm, between two side walls 70 mm high.
  {
    const double w = 0.003, bx = 0.16, by = 0.12, bh = 0.04;
    const std::vector<Part> bin{box(Vec3(0, 0, w / 2), Vec3(bx, by, w)),
                                box(Vec3((bx - w) / 2, 0, bh / 2), Vec3(w, by, bh)),
                                box(Vec3(-(bx - w) / 2, 0, bh / 2), Vec3(w, by, bh)),
                                box(Vec3(0, (by - w) / 2, bh / 2), Vec3(bx - 2 * w, w, bh)),
                                box(Vec3(0, -(by - w) / 2, bh / 2), Vec3(bx - 2 * w, w, bh))};
    std::ofstream(out / "meshes" / "scenario" / "bin.stl") << stl("bin", bin);
    const double sx = 0.10, sy = 0.16, t = 0.006, sh = 0.07;
    const std::vector<Part> shelf{box(Vec3(0, 0, t / 2), Vec3(sx, sy, t)),
                                  box(Vec3(0, 0, 0.055 + t / 2), Vec3(sx, sy, t)),
                                  box(Vec3(0, (sy + t) / 2, sh / 2), Vec3(sx, t, sh)),
                                  box(Vec3(0, -(sy + t) / 2, sh / 2), Vec3(sx, t, sh))};
    std::ofstream(out / "meshes" / "scenario" / "shelf.stl") << stl("shelf", shelf);
  }
  armkit::RobotModelBuilder b(dh->name());
  for (const armkit::Link& l0 : dh->links()) {
    armkit::Link l;
    l.name = l0.name;
    auto it = parts.find(l.name);
    if (it != parts.end()) {
      l.inertial = inertial_of(it->second);
      armkit::Geometry g;
      g.type = armkit::GeometryType::kMesh;
      g.mesh_uri = "../../meshes/mega6/" + l.name + ".stl";
      l.visuals.push_back(g);
      l.collisions.push_back(g);
      std::ofstream(out / "meshes" / "mega6" / (l.name + ".stl")) << stl(l.name, it->second);
    }
    b.add_link(std::move(l));
  }
  for (int ji : dh->topological_joints()) {
    armkit::Joint j = dh->joint(ji);
    const std::string parent = dh->link(j.parent_link).name, child = dh->link(j.child_link).name;
    b.add_joint(std::move(j), parent, child);
  }
  const armkit::RobotModelPtr model = b.build();
  std::string urdf = armkit::to_urdf(*model);
  urdf.insert(urdf.find("<robot"),
              "<!-- Generated by armkit_mega6gen from robots/mega6/mega6.dh.yaml and servos.yaml;\n"
              "     do not edit by hand: edit the sources and regenerate (see README). -->\n");
  std::ofstream(out / "robots" / "mega6" / "mega6.urdf") << urdf;
  std::ofstream(out / "robots" / "mega6" / "mega6.joint_limits.yaml")
      << armkit::to_joint_limits_yaml(*model);
  std::cout << "mega6: " << model->num_links() << " links, total mass " << model->total_mass()
            << " kg; wrote " << (out / "robots" / "mega6").string() << " and "
            << (out / "meshes" / "mega6").string() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path src = ".", out;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--source-dir")
      src = argv[i + 1];
    else if (a == "--out-dir")
      out = argv[i + 1];
    else {
      std::cerr << "usage: armkit_mega6gen --source-dir DIR --out-dir DIR\n";
      return 2;
    }
  }
  if (out.empty()) out = src;
  try {
    return run(src, out);
  } catch (const std::exception& e) {
    std::cerr << "armkit_mega6gen: " << e.what() << "\n";
    return 2;
  }
}
