// Tests of the SVG plot writer: the output parses as XML, data land on the pixels the tick labels
// promise, ticks are 1/2/5 steps covering the data, text is escaped, NaN breaks lines, equal axes
// keep one scale, and bad input is rejected with a message naming what is wrong.

#include "armkit/bench/svg_plot.hpp"

#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "armkit/core/error.hpp"

namespace armkit::bench {
namespace {

using tinyxml2::XMLElement;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// A parsed SVG with the queries the tests need.
struct Svg {
  explicit Svg(const std::string& text) {
    const auto rc = doc.Parse(text.c_str(), text.size());
    ok = rc == tinyxml2::XML_SUCCESS && doc.RootElement() != nullptr &&
         std::string(doc.RootElement()->Name()) == "svg";
    if (!ok) ADD_FAILURE() << "not well-formed: " << doc.ErrorStr() << "\n" << text;
  }

  // Every element (depth first) that `keep` accepts.
  std::vector<const XMLElement*> all(const std::function<bool(const XMLElement&)>& keep) const {
    std::vector<const XMLElement*> found;
    std::function<void(const XMLElement*)> walk = [&](const XMLElement* e) {
      for (; e != nullptr; e = e->NextSiblingElement()) {
        if (keep(*e)) found.push_back(e);
        walk(e->FirstChildElement());
      }
    };
    walk(doc.RootElement());
    return found;
  }
  std::vector<const XMLElement*> of_class(const std::string& cls) const {
    return all([&](const XMLElement& e) { return e.Attribute("class", cls.c_str()) != nullptr; });
  }
  std::vector<const XMLElement*> named(const std::string& name) const {
    return all([&](const XMLElement& e) { return name == e.Name(); });
  }

  tinyxml2::XMLDocument doc;
  bool ok = false;
};

struct Frame {
  double left, top, right, bottom;
};

Frame frame_of(const Svg& svg) {
  const auto rects = svg.of_class("frame");
  EXPECT_EQ(rects.size(), 1u);
  if (rects.empty()) return {0, 0, 0, 0};
  const XMLElement& r = *rects[0];
  const double x = r.DoubleAttribute("x");
  const double y = r.DoubleAttribute("y");
  return {x, y, x + r.DoubleAttribute("width"), y + r.DoubleAttribute("height")};
}

// A tick: the value its label says and the pixel coordinate along its axis.
struct Tick {
  double value;
  double pixel;
};

std::vector<Tick> ticks_of(const Svg& svg, bool x_axis) {
  std::vector<Tick> ticks;
  for (const XMLElement* e : svg.of_class(x_axis ? "x-tick" : "y-tick")) {
    const std::string label = e->GetText() ? e->GetText() : "";
    char* end = nullptr;
    const double v = std::strtod(label.c_str(), &end);
    EXPECT_TRUE(!label.empty() && *end == '\0') << "tick label '" << label << "'";
    ticks.push_back({v, e->DoubleAttribute(x_axis ? "x" : "y")});
  }
  return ticks;
}

// The pixel of data value v according to the first and last tick (the axis map is linear).
double pixel_of(const std::vector<Tick>& ticks, double v) {
  const Tick& a = ticks.front();
  const Tick& b = ticks.back();
  return a.pixel + (v - a.value) * (b.pixel - a.pixel) / (b.value - a.value);
}

// Pixels per data unit along an axis.
double scale_of(const std::vector<Tick>& ticks) {
  return std::abs((ticks.back().pixel - ticks.front().pixel) /
                  (ticks.back().value - ticks.front().value));
}

std::vector<std::pair<double, double>> polyline_points(const XMLElement& e) {
  std::vector<std::pair<double, double>> pts;
  std::istringstream in(e.Attribute("points"));
  std::string pair;
  while (in >> pair) {
    const auto comma = pair.find(',');
    pts.emplace_back(std::stod(pair.substr(0, comma)), std::stod(pair.substr(comma + 1)));
  }
  return pts;
}

Plot line_plot(std::vector<double> x, std::vector<double> y) {
  Plot p;
  p.title = "t";
  p.series.push_back({"s", std::move(x), std::move(y)});
  return p;
}

// Checks the 1/2/5 × 10^k property of an axis and that it covers [lo, hi].
void expect_nice(const std::vector<Tick>& ticks, double lo, double hi) {
  ASSERT_GE(ticks.size(), 3u);
  EXPECT_LE(ticks.size(), 12u);
  const double step = ticks[1].value - ticks[0].value;
  ASSERT_GT(step, 0.0);
  const double exp = std::floor(std::log10(step) + 1e-9);
  const double mantissa = step / std::pow(10.0, exp);
  EXPECT_TRUE(std::abs(mantissa - 1) < 1e-6 || std::abs(mantissa - 2) < 1e-6 ||
              std::abs(mantissa - 5) < 1e-6)
      << "step " << step;
  for (std::size_t i = 1; i < ticks.size(); ++i) {
    EXPECT_NEAR(ticks[i].value - ticks[i - 1].value, step, 1e-9 * step) << "tick " << i;
    EXPECT_NEAR(std::remainder(ticks[i].value, step), 0.0, 1e-6 * step) << ticks[i].value;
  }
  EXPECT_LE(ticks.front().value, lo + 1e-9 * step);
  EXPECT_GE(ticks.back().value, hi - 1e-9 * step);
  EXPECT_LT(ticks.front().value, lo + step) << "more than one step below the data";
  EXPECT_GT(ticks.back().value, hi - step) << "more than one step above the data";
}

TEST(SvgPlot, WellFormedWithEveryPart) {
  Plot p;
  p.title = "Joint 2 step response";
  p.x_label = "time [s]";
  p.y_label = "angle [rad]";
  p.series = {{"angle", {0, 1, 2}, {0, 0.9, 1.0}},
              {"setpoint", {0, 2}, {1, 1}, Series::Style::kDashed, "black"},
              {"", {0.5}, {0.5}, Series::Style::kPoints}};
  p.h_lines = {0.98, 1.02};
  p.v_lines = {1.5};
  const Svg svg(to_svg(p));
  ASSERT_TRUE(svg.ok);
  const XMLElement& root = *svg.doc.RootElement();
  EXPECT_STREQ(root.Attribute("xmlns"), "http://www.w3.org/2000/svg");
  EXPECT_DOUBLE_EQ(root.DoubleAttribute("width"), 720);
  EXPECT_DOUBLE_EQ(root.DoubleAttribute("height"), 420);
  EXPECT_STREQ(svg.of_class("title").at(0)->GetText(), "Joint 2 step response");
  EXPECT_STREQ(svg.of_class("x-label").at(0)->GetText(), "time [s]");
  EXPECT_STREQ(svg.of_class("y-label").at(0)->GetText(), "angle [rad]");
  const auto legend = svg.of_class("legend-entry");  // unnamed series are not listed
  ASSERT_EQ(legend.size(), 2u);
  EXPECT_STREQ(legend[1]->GetText(), "setpoint");
  EXPECT_EQ(svg.of_class("series").size(), 3u);
  EXPECT_EQ(svg.of_class("h-line").size(), 2u);
  EXPECT_EQ(svg.of_class("v-line").size(), 1u);

  const auto lines = svg.named("polyline");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0]->Attribute("stroke-dasharray"), nullptr);
  EXPECT_NE(lines[1]->Attribute("stroke-dasharray"), nullptr);
  EXPECT_STREQ(lines[1]->Attribute("stroke"), "black");
  EXPECT_STRNE(lines[0]->Attribute("stroke"), "black");  // palette colour
}

TEST(SvgPlot, DataAtTheAxisEndsLandOnTheFrame) {
  // 0..10 and 0..5 are tick-aligned, so the axes are exactly the data range.
  const Svg svg(to_svg(line_plot({0, 10, 5}, {0, 5, 2.5})));
  ASSERT_TRUE(svg.ok);
  const Frame f = frame_of(svg);
  const auto pts = polyline_points(*svg.named("polyline").at(0));
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_NEAR(pts[0].first, f.left, 0.01);     // minimum x: left edge
  EXPECT_NEAR(pts[0].second, f.bottom, 0.01);  // minimum y: bottom edge
  EXPECT_NEAR(pts[1].first, f.right, 0.01);
  EXPECT_NEAR(pts[1].second, f.top, 0.01);
  EXPECT_NEAR(pts[2].first, 0.5 * (f.left + f.right), 0.01);
  EXPECT_NEAR(pts[2].second, 0.5 * (f.top + f.bottom), 0.01);
}

TEST(SvgPlot, RandomDataMapThroughTheTicks) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const double x0 = std::uniform_real_distribution<double>(-1e3, 1e3)(rng);
    const double ys = std::pow(10.0, std::uniform_real_distribution<double>(-5, 6)(rng));
    std::normal_distribution<double> n(0.0, 1.0);
    Plot p;
    p.equal_axes = trial % 5 == 0;
    for (int s = 0; s < 3; ++s) {
      Series ser{"joint " + std::to_string(s), {}, {}};
      ser.style = s == 2 ? Series::Style::kPoints : Series::Style::kLine;
      for (int i = 0; i < 40; ++i) {
        ser.x.push_back(x0 + 0.1 * i + (p.equal_axes ? ys * n(rng) : 0.0));
        ser.y.push_back(ys * n(rng));
      }
      p.series.push_back(ser);
    }
    const Svg svg(to_svg(p));
    ASSERT_TRUE(svg.ok);
    const auto xt = ticks_of(svg, true);
    const auto yt = ticks_of(svg, false);
    ASSERT_GE(xt.size(), 2u);
    ASSERT_GE(yt.size(), 2u);
    const Frame f = frame_of(svg);
    std::vector<std::pair<double, double>> drawn;
    for (const XMLElement* e : svg.named("polyline"))
      for (const auto& pt : polyline_points(*e)) drawn.push_back(pt);
    for (const XMLElement* e : svg.named("circle"))
      if (e->DoubleAttribute("r") == 3)
        drawn.emplace_back(e->DoubleAttribute("cx"), e->DoubleAttribute("cy"));
    // + 1: the point series' legend marker, drawn after the data.
    ASSERT_EQ(drawn.size(), 3u * 40u + 1u) << "trial " << trial;
    std::size_t k = 0;
    for (const Series& s : p.series)
      for (std::size_t i = 0; i < s.x.size(); ++i, ++k) {
        // Two decimals of pixels, and the tick labels round their values: a small slack.
        EXPECT_NEAR(drawn[k].first, pixel_of(xt, s.x[i]), 0.02) << "trial " << trial;
        EXPECT_NEAR(drawn[k].second, pixel_of(yt, s.y[i]), 0.02) << "trial " << trial;
        EXPECT_GE(drawn[k].first, f.left - 0.01);
        EXPECT_LE(drawn[k].first, f.right + 0.01);
        EXPECT_GE(drawn[k].second, f.top - 0.01);
        EXPECT_LE(drawn[k].second, f.bottom + 0.01);
      }
    if (p.equal_axes) {
      EXPECT_NEAR(scale_of(xt), scale_of(yt), 2e-4 * scale_of(xt));
    }
  }
}

TEST(SvgPlot, TicksAreNiceStepsCoveringTheData) {
  const std::vector<std::pair<double, double>> ranges = {
      {0, 1},        {0, 10},      {-3.7, 12.2}, {0.013, 0.0171}, {1000, 1000.3},
      {-2e-6, 7e-6}, {3e6, 4.2e7}, {-1, -0.2},   {0, 299.9},      {1.5e-9, 2.5e-9},
      {-5e11, 5e11}, {0.98, 1.02}, {17, 17.05}};
  for (const auto& [lo, hi] : ranges) {
    SCOPED_TRACE("range " + std::to_string(lo) + " .. " + std::to_string(hi));
    const Svg svg(to_svg(line_plot({lo, hi}, {hi, lo})));
    ASSERT_TRUE(svg.ok);
    const auto xt = ticks_of(svg, true);
    const auto yt = ticks_of(svg, false);
    expect_nice(xt, lo, hi);
    expect_nice(yt, lo, hi);
    const Frame f = frame_of(svg);  // ends on ticks
    EXPECT_NEAR(xt.front().pixel, f.left, 0.01);
    EXPECT_NEAR(xt.back().pixel, f.right, 0.01);
    EXPECT_NEAR(yt.front().pixel, f.bottom, 0.01);
    EXPECT_NEAR(yt.back().pixel, f.top, 0.01);
    for (const XMLElement* e : svg.of_class("y-tick")) {  // compact: no "1.50", "e+06", "e-05"
      const std::string label = e->GetText();
      EXPECT_EQ(label.find("e+"), std::string::npos) << label;
      EXPECT_EQ(label.find("e-0"), std::string::npos) << label;
      const auto dot = label.find('.');
      const auto e_pos = label.find('e');
      const std::string mantissa = label.substr(0, e_pos);
      if (dot != std::string::npos) {
        EXPECT_NE(mantissa.back(), '0') << label;
      }
      EXPECT_LE(label.size(), 8u) << label;
    }
  }
}

TEST(SvgPlot, TickLabelsAreCompact) {
  Svg svg(to_svg(line_plot({0, 1}, {0, 2e6})));
  ASSERT_TRUE(svg.ok);
  std::vector<std::string> x;
  for (const XMLElement* e : svg.of_class("x-tick")) x.emplace_back(e->GetText());
  EXPECT_EQ(x, (std::vector<std::string>{"0", "0.2", "0.4", "0.6", "0.8", "1"}));
  std::vector<std::string> y;
  for (const XMLElement* e : svg.of_class("y-tick")) y.emplace_back(e->GetText());
  EXPECT_EQ(y, (std::vector<std::string>{"0", "5e5", "1e6", "1.5e6", "2e6"}));
}

TEST(SvgPlot, TextIsEscaped) {
  const std::string nasty = "a<b & \"c\" > 'd' </text>";
  Plot p = line_plot({0, 1}, {0, 1});
  p.title = nasty;
  p.x_label = nasty;
  p.series[0].name = nasty;
  p.series[0].color = "red\"/><script>";
  p.y_label = std::string("bell\a and nul") + '\0' + "!";
  const std::string text = to_svg(p);
  EXPECT_EQ(text.find("<script>"), std::string::npos);
  const Svg svg(text);
  ASSERT_TRUE(svg.ok);
  EXPECT_EQ(svg.of_class("title").at(0)->GetText(), nasty);
  EXPECT_EQ(svg.of_class("x-label").at(0)->GetText(), nasty);
  EXPECT_EQ(svg.of_class("legend-entry").at(0)->GetText(), nasty);
  EXPECT_STREQ(svg.of_class("y-label").at(0)->GetText(), "bell and nul!");  // controls dropped
}

TEST(SvgPlot, NonFinitePointsAreSkippedAndBreakTheLine) {
  Plot p = line_plot({0, 1, 2, 3, 4, 5, kNaN, 7}, {1, kNaN, 2, 3, kInf, 4, 5, 6});
  p.h_lines = {kNaN, 2.5};
  p.v_lines = {-kInf};
  const std::string text = to_svg(p);
  EXPECT_EQ(text.find("nan"), std::string::npos);
  EXPECT_EQ(text.find("inf"), std::string::npos);
  const Svg svg(text);
  ASSERT_TRUE(svg.ok);
  // Runs: {0} {2,3} {5} {7}: one polyline, and lone points as small dots.
  const auto lines = svg.named("polyline");
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(polyline_points(*lines[0]).size(), 2u);
  EXPECT_EQ(svg.named("circle").size(), 3u);
  EXPECT_EQ(svg.of_class("h-line").size(), 1u);
  EXPECT_EQ(svg.of_class("v-line").size(), 0u);
  const auto xt = ticks_of(svg, true);  // the range ignores the skipped points
  EXPECT_EQ(xt.front().value, 0.0);
  EXPECT_EQ(xt.back().value, 7.0);

  p.series[0].style = Series::Style::kPoints;
  const Svg points(to_svg(p));
  ASSERT_TRUE(points.ok);
  EXPECT_EQ(points.named("circle").size(), 5u + 1u);  // 5 finite points + the legend marker
}

TEST(SvgPlot, EmptyAndConstantDataStillMakeAPlot) {
  std::vector<Plot> plots;
  plots.emplace_back();                     // no series at all
  plots.push_back(line_plot({}, {}));       // an empty series
  plots.push_back(line_plot({kNaN}, {1}));  // nothing finite
  plots.push_back(line_plot({3, 3, 3}, {2, 2, 2}));
  plots.push_back(line_plot({0}, {0}));
  plots.push_back(line_plot({1e-300, 1e-300}, {5e8, 5e8}));
  Plot constant = line_plot({3, 3}, {2, 2});
  constant.equal_axes = true;
  plots.push_back(constant);
  for (std::size_t i = 0; i < plots.size(); ++i) {
    SCOPED_TRACE("plot " + std::to_string(i));
    const std::string text = to_svg(plots[i]);
    EXPECT_EQ(text.find("nan"), std::string::npos);
    EXPECT_EQ(text.find("inf"), std::string::npos);
    const Svg svg(text);
    ASSERT_TRUE(svg.ok);
    const Frame f = frame_of(svg);
    EXPECT_GT(f.right - f.left, 100);
    EXPECT_GT(f.bottom - f.top, 100);
    const auto xt = ticks_of(svg, true);
    const auto yt = ticks_of(svg, false);
    ASSERT_GE(xt.size(), 2u);
    ASSERT_GE(yt.size(), 2u);
    for (const auto& s : plots[i].series)
      for (std::size_t k = 0; k < s.x.size(); ++k) {
        if (!std::isfinite(s.x[k])) continue;
        EXPECT_GT(pixel_of(xt, s.x[k]), f.left);  // strictly inside: the range was widened
        EXPECT_LT(pixel_of(xt, s.x[k]), f.right);
        EXPECT_GT(pixel_of(yt, s.y[k]), f.top);
        EXPECT_LT(pixel_of(yt, s.y[k]), f.bottom);
      }
  }
}

TEST(SvgPlot, EqualAxesKeepOneScaleAndCircleStaysRound) {
  Plot p;
  p.equal_axes = true;
  Series ring{"trial", {}, {}, Series::Style::kPoints};
  for (int i = 0; i < 20; ++i) {  // a circle of radius 0.05 mm around (0.3, -0.1) mm
    ring.x.push_back(0.3 + 0.05 * std::cos(0.1 * std::numbers::pi * i));
    ring.y.push_back(-0.1 + 0.05 * std::sin(0.1 * std::numbers::pi * i));
  }
  p.series = {ring, {"mean", {0.3}, {-0.1}, Series::Style::kPoints, "black"}};
  const Svg svg(to_svg(p));
  ASSERT_TRUE(svg.ok);
  const auto xt = ticks_of(svg, true);
  const auto yt = ticks_of(svg, false);
  EXPECT_NEAR(scale_of(xt), scale_of(yt), 2e-4 * scale_of(xt));
  EXPECT_NEAR(xt[1].value - xt[0].value, yt[1].value - yt[0].value, 1e-12);  // square grid
  const auto dots = svg.named("circle");
  ASSERT_EQ(dots.size(), 20u + 1u + 2u);  // ring, mean, two legend markers
  const double cx = dots[20]->DoubleAttribute("cx");
  const double cy = dots[20]->DoubleAttribute("cy");
  const double radius_px = 0.05 * scale_of(xt);
  EXPECT_GT(radius_px, 50);  // the ring fills a good part of the frame
  for (int i = 0; i < 20; ++i)
    EXPECT_NEAR(
        std::hypot(dots[i]->DoubleAttribute("cx") - cx, dots[i]->DoubleAttribute("cy") - cy),
        radius_px, 0.02);
}

TEST(SvgPlot, MismatchedSeriesNamesTheSeries) {
  Plot p = line_plot({0, 1}, {0, 1});
  p.title = "tracking";
  p.series.push_back({"joint 3", {0, 1, 2}, {0, 1}});
  try {
    (void)to_svg(p);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(),
                 "to_svg: plot 'tracking': series 'joint 3' has 3 x values but 2 y values");
  }
}

TEST(SvgPlot, TooSmallOrOverflowingPlotsThrow) {
  Plot p = line_plot({0, 1}, {0, 1});
  p.width_px = 100;
  EXPECT_THROW((void)to_svg(p), InvalidArgument);
  p.width_px = kNaN;
  try {
    (void)to_svg(p);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("leaves no room for the plot frame"), std::string::npos)
        << e.what();
  }
  for (const Plot& huge :
       {line_plot({-1.5e308, 1.5e308}, {0, 1}), line_plot({0, 1}, {1.7e308, 1.7e308})}) {
    try {
      (void)to_svg(huge);
      FAIL() << "no exception";
    } catch (const InvalidArgument& e) {
      EXPECT_STREQ(e.what(), "to_svg: plot 't': values beyond ±1e300 cannot be plotted");
    }
  }
}

// The file is replaced, not written into: a second name (a hard link) of the old file keeps the
// old text, and no temporary file is left beside it.
TEST(SvgPlot, WriteSvgReplacesTheFileWhole) {
  namespace fs = std::filesystem;
  const auto dir = fs::temp_directory_path() / ("armkit_svg_replace_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto file = dir / "plot.svg", other = dir / "old.svg";
  { std::ofstream(file) << "old"; }
  fs::create_hard_link(file, other);
  const Plot p = line_plot({0, 1}, {2, 3});
  write_svg(file, p);
  auto text = [](const fs::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  EXPECT_EQ(text(file), to_svg(p));
  EXPECT_EQ(text(other), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
  fs::remove_all(dir);
}

TEST(SvgPlot, WriteSvgWritesTheFileOrNamesIt) {
  const auto dir = std::filesystem::temp_directory_path() / "armkit_svg_plot_test";
  std::filesystem::create_directories(dir);
  const Plot p = line_plot({0, 1}, {2, 3});
  const auto file = dir / "plot.svg";
  write_svg(file, p);
  std::ifstream in(file, std::ios::binary);
  const std::string back((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(back, to_svg(p));

  const auto missing = dir / "no such dir" / "plot.svg";
  try {
    write_svg(missing, p);
    FAIL() << "no exception";
  } catch (const FileError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("write_svg: " + missing.string() + ": cannot write (", 0), 0u) << what;
  }
  std::filesystem::remove_all(dir);

  if (!std::filesystem::exists("/dev/full")) return;  // opens, but every write fails
  try {
    write_svg("/dev/full", p);
    FAIL() << "no exception";
  } catch (const FileError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("write_svg: /dev/full: cannot write (No space left", 0),
              0u)
        << e.what();
  }
}

}  // namespace
}  // namespace armkit::bench
