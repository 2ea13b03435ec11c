#pragma once
/// @file
/// A small, dependency-free writer of line and scatter plots as standalone SVG documents (the
/// benchmark plots of `armkit control-bench --plots`), meant to be opened in a browser.
///
/// Layout: title on top, the plot frame with grid and tick labels, axis labels below and left,
/// and a legend right of the frame listing every series that has a name. Ticks are multiples of
/// 1, 2 or 5 × 10^k and the axes are widened to the nearest tick around the data (and the
/// reference lines), so the frame's edges sit on ticks unless `equal_axes` widens one axis more.

#include <filesystem>
#include <string>
#include <vector>

namespace armkit::bench {

/// One data series: the points (x[i], y[i]) in the plot's data units.
struct Series {
  /// How the points are drawn.
  enum class Style {
    kLine,    ///< solid polyline through the points in order
    kDashed,  ///< dashed polyline through the points in order
    kPoints,  ///< one dot per point, not connected
  };

  /// Legend text; a series without a name is drawn but not listed in the legend.
  std::string name;
  /// Abscissae, data units. Same size as `y`. A point with a non-finite coordinate is not drawn
  /// and breaks the line there.
  std::vector<double> x;
  std::vector<double> y;  ///< ordinates, data units; same size as `x`
  Style style = Style::kLine;
  /// Any SVG colour ("#1f77b4", "red"); empty: colour number (series index mod 10) of a palette.
  /// The `{}` lets `Series{name, x, y}` leave it out without -Wmissing-field-initializers.
  std::string color{};
};

/// A whole plot: what `to_svg` draws.
struct Plot {
  std::string title;    ///< drawn above the frame; may be empty
  std::string x_label;  ///< drawn below the x axis, with the unit, e.g. "time [s]"; may be empty
  std::string y_label;  ///< drawn left of the y axis, rotated; may be empty
  std::vector<Series> series;
  /// Dashed horizontal reference lines across the frame at these y values (data units), e.g. a
  /// setpoint's settling band. They are kept inside the axis range; non-finite values are skipped.
  std::vector<double> h_lines;
  /// Dashed vertical reference lines at these x values (data units); like `h_lines`.
  std::vector<double> v_lines;
  /// Same pixels per data unit on both axes (a circle in the data is a circle on screen); the
  /// axis with room to spare is widened symmetrically and both axes use the same tick step.
  bool equal_axes = false;
  double width_px = 720;   ///< size of the whole image, px
  double height_px = 420;  ///< size of the whole image, px
};

/// The SVG 1.1 document (UTF-8, with XML declaration) that draws `plot`. Text is XML-escaped and
/// control characters other than tab and newline are dropped, so the output is well-formed for
/// any (UTF-8) input. A plot without any finite point still gets a frame and axes (0 to 1); a
/// range of equal values is widened by 10% of the value (±1 around zero).
/// @throws armkit::InvalidArgument naming the plot and the series when a series' x and y differ
///   in size, when the size leaves no room for the frame (less than 40 px either way, or not
///   finite), or when a finite value to plot is beyond ±1e300.
[[nodiscard]] std::string to_svg(const Plot& plot);

/// Writes `to_svg(plot)` to `path`, replacing the file whole (through a temporary file beside it,
/// renamed over it: a failed or killed write leaves the old file); the directory must exist.
/// @throws armkit::InvalidArgument as to_svg does, before the file is touched.
/// @throws armkit::FileError "write_svg: PATH: cannot write (reason)".
void write_svg(const std::filesystem::path& path, const Plot& plot);

}  // namespace armkit::bench
