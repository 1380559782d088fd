#include "fogslam_io/picture.h"

#include <mrpt/img/CImage.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "fogslam_io/file_util.h"
#include "fogslam_io/log_reader.h"

namespace fogslam_io {
namespace {

using mrpt::img::CImage;
using mrpt::img::TColor;

TColor ToColor(const Rgb& c) { return TColor(c.r, c.g, c.b); }

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Encodes `image` as PNG to a temporary name beside `path` (it must end in .png, which
// is how the codec is chosen) and renames it into place.
void SavePng(const CImage& image, const std::string& path) {
  if (!EndsWith(path, ".png"))
    throw std::runtime_error(path + ": a picture's file name must end in .png");
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const std::string dir_name = dir.empty() ? "." : dir.string();
  if (::access(dir_name.c_str(), W_OK) != 0)
    throw std::runtime_error(path + ": cannot write: directory " + dir_name + " " +
                             (errno == ENOENT ? "does not exist" : std::strerror(errno)));
  const std::string tmp = path + ".tmp.png";
  bool ok = false;
  std::string why;
  try {
    ok = image.saveToFile(tmp);
  } catch (const std::exception& e) {
    why = std::string(": ") + e.what();
  }
  if (!ok) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot write PNG" + why);
  }
  CommitFile(tmp, path);
}

// A three-channel image of grey levels (row 0 first).
CImage GreyImage(int width, int height, const std::vector<uint8_t>& grey) {
  CImage image(width, height, mrpt::img::CH_RGB);
  for (int row = 0; row < height; ++row) {
    uint8_t* p = image.ptrLine<uint8_t>(row);
    const uint8_t* g = grey.data() + size_t(row) * width;
    for (int x = 0; x < width; ++x) p[3 * x] = p[3 * x + 1] = p[3 * x + 2] = g[x];
  }
  return image;
}

// World (m) to pixel: column from x, row from y (row 0 the top).
struct PixelFrame {
  double x0, y0, resolution;
  int height;
  int Col(double x) const { return static_cast<int>(std::floor((x - x0) / resolution)); }
  int Row(double y) const {
    return height - 1 - static_cast<int>(std::floor((y - y0) / resolution));
  }
};

// cv::line clips to the image, but its coordinates are ints: keep far-off points finite.
int Clamp(int v) { return std::clamp(v, -100000, 100000); }

void Polyline(CImage* image, const PixelFrame& f, const std::vector<TrajectoryRow>& rows,
              const TColor& colour) {
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& a = rows[i == 0 ? 0 : i - 1].pose;
    const auto& b = rows[i].pose;
    image->line(Clamp(f.Col(a.x)), Clamp(f.Row(a.y)), Clamp(f.Col(b.x)), Clamp(f.Row(b.y)), colour,
                1);
  }
}

// A step of 1, 2 or 5 times a power of ten giving about `ticks` intervals over [0, max].
double NiceStep(double max, int ticks) {
  const double raw = max / ticks;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * p) return m * p;
  return 10.0 * p;
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

constexpr int kCharW = 6, kCharH = 13;  // the "6x13" font

void Text(CImage* image, int x, int y, const std::string& s, const TColor& c = TColor(0, 0, 0)) {
  image->selectTextFont("6x13");
  image->textOut(x, y, s, c);
}

}  // namespace

void WriteMapPng(const mrpt::maps::COccupancyGridMap2D& grid,
                 const std::vector<TrajectoryRow>& trajectory, const std::string& path) {
  WriteMapPngTrajectories(grid, {trajectory}, path);
}

void WriteMapPngTrajectories(const mrpt::maps::COccupancyGridMap2D& grid,
                             const std::vector<std::vector<TrajectoryRow>>& trajectories,
                             const std::string& path) {
  const int w = static_cast<int>(grid.getSizeX()), h = static_cast<int>(grid.getSizeY());
  if (w == 0 || h == 0) throw std::runtime_error(path + ": the grid is empty");
  std::vector<uint8_t> grey(size_t(w) * h);
  for (int row = 0; row < h; ++row)
    for (int cx = 0; cx < w; ++cx) {
      const CellClass c = ClassifyCell(grid.getCell(cx, h - 1 - row));
      grey[size_t(row) * w + cx] = c == CellClass::kOccupied ? kOccupiedRgb.r
                                   : c == CellClass::kFree   ? kFreeRgb.r
                                                             : kUnknownRgb.r;
    }
  CImage image = GreyImage(w, h, grey);
  const PixelFrame frame{grid.getXMin(), grid.getYMin(), grid.getResolution(), h};
  for (const auto& trajectory : trajectories)
    Polyline(&image, frame, trajectory, ToColor(kTrajectoryRgb));
  SavePng(image, path);
}

MapImage ReadMapYaml(const std::string& yaml_path) {
  std::ifstream in(yaml_path);
  if (!in) throw LogError(yaml_path, 0, "cannot open map YAML");
  MapImage map;
  std::string image_name, line;
  bool has_resolution = false, has_origin = false;
  long n = 0;
  while (std::getline(in, line)) {
    ++n;
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = line.substr(0, colon);
    std::string value = line.substr(colon + 1);
    value.erase(0, value.find_first_not_of(" \t"));
    value.erase(value.find_last_not_of(" \t\r") + 1);
    if (key == "image") {
      image_name = value;
    } else if (key == "resolution") {
      char* end = nullptr;
      map.resolution_m = std::strtod(value.c_str(), &end);
      if (end == value.c_str() || !(map.resolution_m > 0.0) || !std::isfinite(map.resolution_m))
        throw LogError(yaml_path, n, "resolution must be a number > 0, got '" + value + "'");
      has_resolution = true;
    } else if (key == "origin") {
      double z = 0.0;
      if (std::sscanf(value.c_str(), "[%lf , %lf , %lf ]", &map.origin_x_m, &map.origin_y_m, &z) !=
              3 ||
          !std::isfinite(map.origin_x_m) || !std::isfinite(map.origin_y_m))
        throw LogError(yaml_path, n, "origin must be [x, y, yaw], got '" + value + "'");
      has_origin = true;
    }
  }
  if (image_name.empty() || !has_resolution || !has_origin)
    throw LogError(yaml_path, 0, "a map YAML needs image, resolution and origin");
  std::filesystem::path pgm = image_name;
  if (pgm.is_relative()) pgm = std::filesystem::path(yaml_path).parent_path() / pgm;
  std::ifstream p(pgm, std::ios::binary);
  if (!p) throw LogError(pgm.string(), 0, "cannot open the map's image");
  std::string magic;
  p >> magic;
  auto next_number = [&]() {
    p >> std::ws;
    while (p.peek() == '#') {
      std::string comment;
      std::getline(p, comment);
      p >> std::ws;
    }
    long v = -1;
    p >> v;
    return v;
  };
  const long w = next_number(), h = next_number(), maxval = next_number();
  if (magic != "P5" || w <= 0 || h <= 0 || w > 100000 || h > 100000 || maxval != 255)
    throw LogError(pgm.string(), 0, "not a binary 8-bit PGM (P5, maxval 255)");
  p.get();  // the single whitespace after maxval
  map.width = static_cast<int>(w);
  map.height = static_cast<int>(h);
  map.grey.resize(size_t(w) * h);
  p.read(reinterpret_cast<char*>(map.grey.data()), static_cast<std::streamsize>(map.grey.size()));
  if (p.gcount() != static_cast<std::streamsize>(map.grey.size()))
    throw LogError(
        pgm.string(), 0,
        "the image ends before its " + std::to_string(w) + "x" + std::to_string(h) + " pixels");
  return map;
}

Rgb ErrorColour(double value, double scale_max) {
  const double t = scale_max > 0.0 ? std::clamp(value / scale_max, 0.0, 1.0) : 1.0;
  // green (0, 170, 0) -> yellow (230, 200, 0) -> red (220, 0, 0)
  auto mix = [](double a, double b, double u) {
    return static_cast<uint8_t>(std::lround(a + (b - a) * u));
  };
  if (t < 0.5) return {mix(0, 230, 2 * t), mix(170, 200, 2 * t), 0};
  return {mix(230, 220, 2 * t - 1), mix(200, 0, 2 * t - 1), 0};
}

void WriteRelationErrorPng(const MapImage& map, const EvalResult& result, const std::string& path) {
  if (map.width <= 0 || map.height <= 0) throw std::runtime_error(path + ": the map is empty");
  // The map, and beneath it a white strip for the legend.
  std::vector<uint8_t> grey = map.grey;
  grey.resize(size_t(map.width) * (map.height + kLegendStripPx), 255);
  CImage image = GreyImage(map.width, map.height + kLegendStripPx, grey);
  const PixelFrame frame{map.origin_x_m, map.origin_y_m, map.resolution_m, map.height};
  Polyline(&image, frame, result.trajectory, TColor(90, 110, 160));
  const auto& rows = result.relations.rows;
  std::vector<double> errors;
  for (const auto& r : rows) errors.push_back(r.trans_err_m);
  double scale = 0.001;
  if (!errors.empty()) {
    std::vector<double> sorted = errors;
    std::sort(sorted.begin(), sorted.end());
    scale = std::max(scale, sorted[std::min(sorted.size() - 1, size_t(0.95 * sorted.size()))]);
  }
  std::vector<size_t> order(rows.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return errors[a] < errors[b]; });
  for (size_t i : order) {
    const auto& r = rows[i];
    if (r.scan_a >= result.poses.size() || r.scan_b >= result.poses.size()) continue;
    const Pose2D& a = result.poses[r.scan_a];
    const Pose2D& b = result.poses[r.scan_b];
    image.line(Clamp(frame.Col(a.x)), Clamp(frame.Row(a.y)), Clamp(frame.Col(b.x)),
               Clamp(frame.Row(b.y)), ToColor(ErrorColour(r.trans_err_m, scale)), 2);
  }
  // The legend: the colour scale from 0 to `scale`, in the strip beneath the map.
  const int bar_w = 100, x0 = 4, y0 = map.height + 4;
  char hi[64];
  std::snprintf(hi, sizeof(hi), "%.3g m", scale);
  for (int i = 0; i < bar_w; ++i)
    image.line(x0 + i, y0, x0 + i, y0 + 8, ToColor(ErrorColour(scale * i / (bar_w - 1), scale)), 1);
  Text(&image, x0 + bar_w + 6, y0 - 2,
       std::string("0 to ") + hi + " and beyond: relation translational error");
  SavePng(image, path);
}

void WritePlotPng(const std::string& title, const std::string& x_label,
                  const std::vector<PlotPanel>& panels, const std::string& path) {
  if (panels.empty()) throw std::invalid_argument(path + ": a plot needs at least one panel");
  double x_max = 0.0;
  bool any = false;
  for (const auto& p : panels) {
    if (p.x.size() != p.y.size())
      throw std::invalid_argument(path + ": panel '" + p.y_label + "' has " +
                                  std::to_string(p.x.size()) + " x values and " +
                                  std::to_string(p.y.size()) + " y values");
    for (double x : p.x)
      if (std::isfinite(x)) x_max = std::max(x_max, x), any = true;
  }
  if (!any) throw std::invalid_argument(path + ": nothing to plot");
  if (!(x_max > 0.0)) x_max = 1.0;
  const int width = 960, left = 80, right = 30, top = 44, panel_h = 240, gap = 56, bottom = 48;
  const int n = static_cast<int>(panels.size());
  const int height = top + n * panel_h + (n - 1) * gap + gap / 2 + bottom;
  CImage image(width, height, mrpt::img::CH_RGB);
  image.filledRectangle(0, 0, width - 1, height - 1, TColor(255, 255, 255));
  image.selectTextFont("10x20");
  image.textOut(std::max(4, (width - 10 * int(title.size())) / 2), 10, title, TColor(0, 0, 0));
  const double x_step = NiceStep(x_max, 8);
  const int plot_w = width - left - right;
  const TColor grid(225, 225, 225), axis(0, 0, 0);
  const TColor colours[] = {TColor(31, 119, 180), TColor(214, 95, 14), TColor(44, 160, 44)};
  for (int k = 0; k < n; ++k) {
    const auto& p = panels[k];
    const int y_top = top + gap / 2 + k * (panel_h + gap), y_bottom = y_top + panel_h;
    double y_max = 0.0;
    for (double y : p.y)
      if (std::isfinite(y)) y_max = std::max(y_max, y);
    if (!(y_max > 0.0)) y_max = 1.0;
    const double y_step = NiceStep(y_max, 5);
    y_max = y_step * std::ceil(y_max / y_step);
    auto px = [&](double x) { return left + static_cast<int>(std::lround(plot_w * x / x_max)); };
    auto py = [&](double y) {
      return y_bottom - static_cast<int>(std::lround(panel_h * y / y_max));
    };
    for (double y = 0.0; y <= y_max * (1 + 1e-9); y += y_step) {
      image.line(left, py(y), left + plot_w, py(y), grid, 1);
      const std::string s = Number(y);
      Text(&image, left - 6 - kCharW * int(s.size()), py(y) - kCharH / 2, s);
    }
    for (double x = 0.0; x <= x_max * (1 + 1e-9); x += x_step) {
      image.line(px(x), y_top, px(x), y_bottom, grid, 1);
      const std::string s = Number(x);
      Text(&image, px(x) - kCharW * int(s.size()) / 2, y_bottom + 4, s);
    }
    image.rectangle(left, y_top, left + plot_w, y_bottom, axis, 1);
    Text(&image, left, y_top - kCharH - 4, p.y_label);
    std::vector<size_t> order(p.x.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return p.x[a] < p.x[b]; });
    const TColor c = colours[k % 3];
    const TColor light((c.R + 2 * 255) / 3, (c.G + 2 * 255) / 3, (c.B + 2 * 255) / 3);
    for (size_t i = 1; i < order.size(); ++i) {
      const size_t a = order[i - 1], b = order[i];
      if (!std::isfinite(p.y[a]) || !std::isfinite(p.y[b])) continue;
      image.line(px(p.x[a]), py(std::min(p.y[a], y_max)), px(p.x[b]), py(std::min(p.y[b], y_max)),
                 light, 1);
    }
    for (size_t i : order) {
      if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i])) continue;
      const int X = px(p.x[i]), Y = py(std::min(p.y[i], y_max));
      image.filledRectangle(X - 1, Y - 1, X + 1, Y + 1, c);
    }
  }
  const int last_bottom = top + gap / 2 + (n - 1) * (panel_h + gap) + panel_h;
  Text(&image, left + (plot_w - kCharW * int(x_label.size())) / 2, last_bottom + 24, x_label);
  SavePng(image, path);
}

void WriteRelationErrorPlot(const EvalResult& result, const std::string& title,
                            const std::string& path) {
  PlotPanel trans{"translational error (m)", {}, {}}, rot{"rotational error (deg)", {}, {}};
  for (const auto& r : result.relations.rows) {
    const double t = r.t_a - result.log_start_s;
    trans.x.push_back(t);
    trans.y.push_back(r.trans_err_m);
    rot.x.push_back(t);
    rot.y.push_back(r.rot_err_deg);
  }
  WritePlotPng(title, "time since the log's first scan (s)", {trans, rot}, path);
}

}  // namespace fogslam_io
