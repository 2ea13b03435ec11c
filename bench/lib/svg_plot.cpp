#include "armkit/bench/svg_plot.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <string_view>
#include <utility>

#include "armkit/core/error.hpp"
#include "armkit/core/text.hpp"
#include "file.hpp"

namespace armkit::bench {
namespace {

// Tableau 10: distinct hues that stay apart for the 6 joints of an arm.
constexpr std::array<std::string_view, 10> kPalette = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                                       "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                                                       "#bcbd22", "#17becf"};
constexpr double kCharWidthPx = 7.0;  // rough advance of a 12 px sans-serif character
constexpr double kMinFramePx = 40.0;
constexpr double kMaxMagnitude = 1e300;
constexpr double kXTickPx = 90.0;  // wanted spacing of x ticks, px
constexpr double kYTickPx = 55.0;  // wanted spacing of y ticks, px
// Slack, in steps, when snapping values to multiples of a step (absorbs round-off).
constexpr double kSnap = 1e-7;

void trim_zeros(std::string& s) {
  if (s.find('.') == std::string::npos) return;
  s.erase(s.find_last_not_of('0') + 1);
  if (s.back() == '.') s.pop_back();
}

// to_chars rather than printf or streams: no locale may turn the decimal point into a comma.
std::string format(double v, std::chars_format how, int precision) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v, how, precision);
  return std::string(buf.data(), r.ptr);
}

std::string fixed(double v, int decimals) {
  std::string s = format(v, std::chars_format::fixed, decimals);
  trim_zeros(s);
  return s == "-0" ? "0" : s;
}

// A pixel coordinate: a hundredth of a pixel is invisible.
std::string px(double v) {
  return fixed(v, 2);
}

std::string in_quotes(std::string_view text) {
  return "'" + std::string(text) + "'";
}

// One axis: the data range [lo, hi] shown across the frame and ticks at multiples of step.
struct Axis {
  double lo = 0.0;
  double hi = 1.0;
  double step = 0.2;
  int step_exp = -1;  // step = {1,2,5} × 10^step_exp
  bool sci = false;   // labels as 1.5e6
  std::vector<double> ticks;

  [[nodiscard]] double fraction(double v) const { return (v - lo) / (hi - lo); }
};

// Finite values only; an empty range stays lo > hi.
struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
};

void set_ticks(Axis& a) {
  a.ticks.clear();
  const double first = std::ceil(a.lo / a.step - kSnap);
  const double last = std::floor(a.hi / a.step + kSnap);
  for (double k = first; k <= last; k += 1.0) a.ticks.push_back(k == 0.0 ? 0.0 : k * a.step);
  const double big = std::max(std::abs(a.lo), std::abs(a.hi));
  a.sci = big >= 1e6 || a.step < 1e-4;
}

// The axis around [r.lo, r.hi] with about length_px / tick_px steps of 1, 2 or 5 × 10^k, its
// ends on ticks.
Axis nice_axis(Range r, double length_px, double tick_px) {
  if (r.lo > r.hi) r = {0.0, 1.0};
  const double mag = std::max(std::abs(r.lo), std::abs(r.hi));
  if (!(r.hi - r.lo > 1e-9 * mag)) {  // all equal, or too close to tell apart in labels
    const double pad = mag == 0.0 ? 1.0 : 0.1 * mag;
    r.lo -= pad;
    r.hi += pad;
  }
  // The nice step nearest to the wanted one on a log scale (the thresholds are geometric means).
  const double raw = (r.hi - r.lo) / std::max(1.0, std::floor(length_px / tick_px));
  Axis a;
  a.step_exp = static_cast<int>(std::floor(std::log10(raw)));
  const double norm = raw / std::pow(10.0, a.step_exp);
  double mantissa = norm < 1.414 ? 1.0 : norm < 3.162 ? 2.0 : norm < 7.071 ? 5.0 : 10.0;
  if (mantissa == 10.0) {
    mantissa = 1.0;
    ++a.step_exp;
  }
  a.step = mantissa * std::pow(10.0, a.step_exp);
  a.lo = std::floor(r.lo / a.step + kSnap) * a.step;
  a.hi = std::ceil(r.hi / a.step - kSnap) * a.step;
  set_ticks(a);
  return a;
}

// Just the digits the step needs: 0.5, 1, 1.5 or 2e-5, 2.5e6 (no "+" or leading zeros).
std::string tick_label(const Axis& a, double v) {
  if (std::abs(v) < a.step * kSnap) return "0";
  if (!a.sci) return fixed(v, std::max(0, -a.step_exp));
  // to_chars rounds the mantissa and fixes the exponent ("1.0e-05" for 0.99999999e-5).
  const int digits = static_cast<int>(std::floor(std::log10(std::abs(v)))) - a.step_exp;
  const std::string s = format(v, std::chars_format::scientific, std::clamp(digits, 0, 15));
  const std::size_t e = s.find('e');
  std::string mantissa = s.substr(0, e);
  trim_zeros(mantissa);
  return mantissa + "e" + std::to_string(std::stoi(s.substr(e + 1)));
}

std::string line(double x1, double y1, double x2, double y2, std::string_view attrs) {
  return "<line x1=\"" + px(x1) + "\" y1=\"" + px(y1) + "\" x2=\"" + px(x2) + "\" y2=\"" + px(y2) +
         (attrs.empty() ? "\"" : "\" ") + std::string(attrs) + "/>\n";
}

std::string circle(double cx, double cy, double r, std::string_view color) {
  return "<circle cx=\"" + px(cx) + "\" cy=\"" + px(cy) + "\" r=\"" + px(r) + "\" fill=\"" +
         std::string(color) + "\"/>\n";
}

std::string text(double x, double y, std::string_view cls, std::string_view attrs,
                 std::string_view content) {
  return "<text class=\"" + std::string(cls) + "\" x=\"" + px(x) + "\" y=\"" + px(y) + "\" " +
         std::string(attrs) + ">" + xml_escape(content) + "</text>\n";
}

std::string stroke(const Series& s, std::string_view color) {
  std::string attrs = "fill=\"none\" stroke=\"" + std::string(color) +
                      "\" stroke-width=\"1.5\" stroke-linejoin=\"round\"";
  if (s.style == Series::Style::kDashed) attrs += " stroke-dasharray=\"7 4\"";
  return attrs;
}

/// The colour of series number `i`: its own, or the palette's.
std::string series_color(const Series& s, std::size_t i) {
  return s.color.empty() ? std::string(kPalette[i % kPalette.size()]) : xml_escape(s.color);
}

/// One series: a polyline through each unbroken run of finite points (a lone point as a dot),
/// or one dot per point.
template <class ToX, class ToY>
void append_series(std::string& out, const Series& s, std::size_t i, const ToX& to_x,
                   const ToY& to_y) {
  const std::string color = series_color(s, i);
  out += "<g class=\"series\" data-name=\"" + xml_escape(s.name) + "\">\n";
  std::string points;  // the current unbroken run of a line
  std::size_t run = 0;
  double last_x = 0.0;
  double last_y = 0.0;
  const auto flush = [&] {
    if (run == 1) out += circle(last_x, last_y, 1.5, color);  // a lone point would not show
    if (run > 1) out += "<polyline points=\"" + points + "\" " + stroke(s, color) + "/>\n";
    points.clear();
    run = 0;
  };
  for (std::size_t k = 0; k < s.x.size(); ++k) {
    if (!std::isfinite(s.x[k]) || !std::isfinite(s.y[k])) {
      flush();
      continue;
    }
    last_x = to_x(s.x[k]);
    last_y = to_y(s.y[k]);
    if (s.style == Series::Style::kPoints) {
      out += circle(last_x, last_y, 3, color);
      continue;
    }
    points += (run++ == 0 ? "" : " ") + px(last_x) + "," + px(last_y);
  }
  flush();
  out += "</g>\n";
}

/// The legend right of the frame: every series that has a name.
void append_legend(std::string& out, const Plot& plot, double right, double top) {
  out += "<g class=\"legend\">\n";
  double y = top + 12;
  for (std::size_t i = 0; i < plot.series.size(); ++i) {
    const Series& s = plot.series[i];
    if (s.name.empty()) continue;
    const std::string color = series_color(s, i);
    const double x = right + 12;
    if (s.style == Series::Style::kPoints)
      out += circle(x + 11, y - 4, 3, color);
    else
      out += line(x, y - 4, x + 22, y - 4, stroke(s, color));
    out += text(x + 28, y, "legend-entry", "", s.name);
    y += 18;
  }
  out += "</g>\n";
}

}  // namespace

std::string to_svg(const Plot& plot) {
  const std::string where = "to_svg: plot " + in_quotes(plot.title) + ": ";
  Range xr;
  Range yr;
  for (const Series& s : plot.series) {
    if (s.x.size() != s.y.size())
      throw InvalidArgument(where + "series " + in_quotes(s.name) + " has " +
                            std::to_string(s.x.size()) + " x values but " +
                            std::to_string(s.y.size()) + " y values");
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xr.add(s.x[i]);
      yr.add(s.y[i]);
    }
  }
  for (const double v : plot.v_lines) xr.add(v);
  for (const double v : plot.h_lines) yr.add(v);
  // Beyond this, widening the range or a span of the range can overflow to infinity.
  const auto too_big = [](const Range& r) {
    return r.lo <= r.hi && std::max(std::abs(r.lo), std::abs(r.hi)) > kMaxMagnitude;
  };
  if (too_big(xr) || too_big(yr))
    throw InvalidArgument(where + "values beyond ±1e300 cannot be plotted");

  // Frame position: room for title, tick labels, axis labels and the legend.
  std::size_t legend_chars = 0;
  std::size_t legend_rows = 0;
  for (const Series& s : plot.series) {
    if (s.name.empty()) continue;
    legend_chars = std::max(legend_chars, s.name.size());
    ++legend_rows;
  }
  const double legend_w =
      legend_rows == 0 ? 0.0 : std::min(plot.width_px / 3, 40 + kCharWidthPx * legend_chars);
  const double left = plot.y_label.empty() ? 60 : 80;
  const double top = plot.title.empty() ? 14 : 38;
  // Without a legend the last x tick label still needs room for its right half.
  const double frame_w = plot.width_px - left - (legend_rows == 0 ? 32 : legend_w + 16);
  const double frame_h = plot.height_px - top - (plot.x_label.empty() ? 26 : 46);
  if (!(frame_w >= kMinFramePx && frame_h >= kMinFramePx) || !std::isfinite(frame_w) ||
      !std::isfinite(frame_h))
    throw InvalidArgument(where + "an image of " + fixed(plot.width_px, 1) + " x " +
                          fixed(plot.height_px, 1) + " px leaves no room for the plot frame");
  const double right = left + frame_w;
  const double bottom = top + frame_h;

  Axis ax = nice_axis(xr, frame_w, kXTickPx);
  Axis ay = nice_axis(yr, frame_h, kYTickPx);
  if (plot.equal_axes) {
    // One scale, the one that fits both ranges; the other axis gets wider around its middle.
    const double scale = std::min(frame_w / (ax.hi - ax.lo), frame_h / (ay.hi - ay.lo));
    for (auto [a, length] : {std::pair{&ax, frame_w}, std::pair{&ay, frame_h}}) {
      const double middle = 0.5 * (a->lo + a->hi);
      a->lo = middle - 0.5 * length / scale;
      a->hi = middle + 0.5 * length / scale;
    }
    Axis& coarse = ax.step >= ay.step ? ax : ay;
    Axis& fine = ax.step >= ay.step ? ay : ax;
    fine.step = coarse.step;
    fine.step_exp = coarse.step_exp;
    set_ticks(ax);
    set_ticks(ay);
  }
  const auto to_x = [&](double v) { return left + ax.fraction(v) * frame_w; };
  const auto to_y = [&](double v) { return bottom - ay.fraction(v) * frame_h; };

  std::string out =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" "
      "version=\"1.1\" width=\"" +
      px(plot.width_px) + "\" height=\"" + px(plot.height_px) + "\" viewBox=\"0 0 " +
      px(plot.width_px) + " " + px(plot.height_px) +
      "\" font-family=\"sans-serif\" font-size=\"12\">\n<title>" + xml_escape(plot.title) +
      "</title>\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";

  out += "<g class=\"grid\" stroke=\"#e4e4e4\" stroke-width=\"1\">\n";
  for (const double t : ax.ticks) out += line(to_x(t), top, to_x(t), bottom, "");
  for (const double t : ay.ticks) out += line(left, to_y(t), right, to_y(t), "");
  out += "</g>\n<g class=\"reference\" stroke=\"#555555\" stroke-dasharray=\"4 3\">\n";
  for (const double v : plot.h_lines)
    if (std::isfinite(v)) out += line(left, to_y(v), right, to_y(v), "class=\"h-line\"");
  for (const double v : plot.v_lines)
    if (std::isfinite(v)) out += line(to_x(v), top, to_x(v), bottom, "class=\"v-line\"");
  out += "</g>\n";

  for (std::size_t i = 0; i < plot.series.size(); ++i)
    append_series(out, plot.series[i], i, to_x, to_y);

  out += "<rect class=\"frame\" x=\"" + px(left) + "\" y=\"" + px(top) + "\" width=\"" +
         px(frame_w) + "\" height=\"" + px(frame_h) + "\" fill=\"none\" stroke=\"#333333\"/>\n";
  out += "<g class=\"ticks\" stroke=\"#333333\">\n";
  for (const double t : ax.ticks) out += line(to_x(t), bottom, to_x(t), bottom + 4, "");
  for (const double t : ay.ticks) out += line(left - 4, to_y(t), left, to_y(t), "");
  out += "</g>\n<g class=\"tick-labels\" font-size=\"11\" fill=\"#333333\">\n";
  for (const double t : ax.ticks)
    out += text(to_x(t), bottom + 16, "x-tick", "text-anchor=\"middle\"", tick_label(ax, t));
  for (const double t : ay.ticks)
    out +=
        text(left - 7, to_y(t), "y-tick", "text-anchor=\"end\" dy=\"0.35em\"", tick_label(ay, t));
  out += "</g>\n";

  if (legend_rows > 0) append_legend(out, plot, right, top);
  const double middle_x = left + 0.5 * frame_w;
  if (!plot.title.empty())
    out += text(middle_x, 24, "title",
                "text-anchor=\"middle\" font-size=\"15\" font-weight=\"bold\"", plot.title);
  if (!plot.x_label.empty())
    out += text(middle_x, bottom + 36, "x-label", "text-anchor=\"middle\"", plot.x_label);
  if (!plot.y_label.empty()) {
    const double x = 18;
    const double y = top + 0.5 * frame_h;
    out += text(x, y, "y-label",
                "text-anchor=\"middle\" transform=\"rotate(-90 " + px(x) + " " + px(y) + ")\"",
                plot.y_label);
  }
  out += "</svg>\n";
  return out;
}

void write_svg(const std::filesystem::path& path, const Plot& plot) {
  const std::string svg = to_svg(plot);
  try {
    detail::write_file(path, svg);  // a temporary beside it, renamed over it
  } catch (const FileError& e) {
    throw FileError(std::string("write_svg: ") + e.what());
  }
}

}  // namespace armkit::bench
