#include "cairn/sim/render.hpp"

#include <png.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

namespace cairn::sim {
namespace {

constexpr std::array<std::array<std::uint8_t, 3>, 8> kTrack = {{{230, 25, 75},
                                                               {60, 120, 216},
                                                               {60, 180, 75},
                                                               {245, 130, 48},
                                                               {145, 30, 180},
                                                               {0, 128, 128},
                                                               {240, 50, 230},
                                                               {128, 128, 0}}};

}  // namespace

void Image::Set(int x, int y, std::array<std::uint8_t, 3> c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  std::memcpy(&rgb[(static_cast<std::size_t>(y) * width + x) * 3], c.data(), 3);
}

std::array<std::uint8_t, 3> MaterialColor(Material m) {
  switch (m) {
    case Material::kGround: return {236, 232, 220};
    case Material::kRoad: return {200, 200, 200};
    case Material::kSidewalk: return {215, 210, 200};
    case Material::kRamp: return {215, 210, 200};
    case Material::kBuilding: return {95, 95, 110};
    case Material::kWall: return {60, 60, 60};
    case Material::kCar: return {200, 70, 60};
    case Material::kPole: return {40, 40, 40};
    case Material::kTrunk: return {120, 80, 40};
    case Material::kFoliage: return {70, 150, 70};
    case Material::kContainer: return {40, 110, 170};
    case Material::kFence: return {140, 110, 80};
    case Material::kProp: return {180, 140, 60};
    case Material::kRobot: return {255, 200, 0};
  }
  return {255, 0, 255};
}

Image RenderTopDown(const World& world, const NavGrid& nav, const RenderOptions& o) {
  Image img;
  const double mpp = o.metres_per_pixel;
  img.width = static_cast<int>(std::ceil((world.max.x() - world.min.x()) / mpp));
  img.height = static_cast<int>(std::ceil((world.max.y() - world.min.y()) / mpp));
  img.rgb.assign(static_cast<std::size_t>(img.width) * img.height * 3, 0);
  auto pixel = [&](double x, double y, int& px, int& py) {
    px = static_cast<int>((x - world.min.x()) / mpp);
    py = img.height - 1 - static_cast<int>((y - world.min.y()) / mpp);
  };
  // Ground state from the grid.
  for (int py = 0; py < img.height; ++py) {
    for (int px = 0; px < img.width; ++px) {
      const double x = world.min.x() + (px + 0.5) * mpp, y = world.min.y() + (img.height - 1 - py + 0.5) * mpp;
      std::array<std::uint8_t, 3> c = {120, 120, 120};
      int ci = 0, cj = 0;
      const bool tinted = o.tint && nav.CellOf(x, y, ci, cj) && (*o.tint)[nav.Index(ci, cj)];
      switch (nav.State(x, y)) {
        case CellState::kFree:
          c = nav.Explorable(x, y) ? (tinted ? std::array<std::uint8_t, 3>{214, 232, 246} : std::array<std::uint8_t, 3>{246, 244, 236})
                                   : (nav.Drivable(x, y) ? std::array<std::uint8_t, 3>{205, 205, 205}
                                                         : std::array<std::uint8_t, 3>{225, 222, 210});
          break;
        case CellState::kStep: c = {170, 150, 120}; break;
        case CellState::kSlope: c = {190, 160, 120}; break;
        case CellState::kObstacle: c = {120, 120, 120}; break;
      }
      img.Set(px, py, c);
    }
  }
  // Primitives drawn over in their colours (lowest first, tallest last).
  auto fill_box = [&](const Box& b) {
    const auto col = MaterialColor(b.material);
    const double c = std::cos(b.yaw), s = std::sin(b.yaw);
    const double ex = 0.5 * (std::abs(c) * b.size.x() + std::abs(s) * b.size.y()), ey = 0.5 * (std::abs(s) * b.size.x() + std::abs(c) * b.size.y());
    int x0, y0, x1, y1;
    pixel(b.center.x() - ex, b.center.y() + ey, x0, y0);
    pixel(b.center.x() + ex, b.center.y() - ey, x1, y1);
    for (int py = std::max(0, y0); py <= std::min(img.height - 1, y1); ++py) {
      for (int px = std::max(0, x0); px <= std::min(img.width - 1, x1); ++px) {
        const double x = world.min.x() + (px + 0.5) * mpp - b.center.x(), y = world.min.y() + (img.height - 1 - py + 0.5) * mpp - b.center.y();
        const double lx = c * x + s * y, ly = -s * x + c * y;
        if (std::abs(lx) <= 0.5 * b.size.x() && std::abs(ly) <= 0.5 * b.size.y()) img.Set(px, py, col);
      }
    }
  };
  for (const Box& b : world.boxes) {
    if (Walkable(b.material)) fill_box(b);
  }
  for (const Box& b : world.boxes) {
    if (!Walkable(b.material)) fill_box(b);
  }
  for (const Mesh& m : world.meshes) {
    const auto col = MaterialColor(m.material);
    for (const auto& v : m.vertices) {
      int px, py;
      pixel(v.x(), v.y(), px, py);
      img.Set(px, py, col);
    }
  }
  for (const Cylinder& cy : world.cylinders) {
    const auto col = MaterialColor(cy.material);
    const double r = std::max(cy.radius, mpp);
    for (double y = -r; y <= r; y += mpp * 0.5) {
      for (double x = -r; x <= r; x += mpp * 0.5) {
        if (x * x + y * y > r * r) continue;
        int px, py;
        pixel(cy.center.x() + x, cy.center.y() + y, px, py);
        img.Set(px, py, col);
      }
    }
  }
  for (const auto& [a, b] : o.segments) {
    const int steps = std::max(1, static_cast<int>((b - a).norm() / (0.5 * mpp)));
    for (int s = 0; s <= steps; ++s) {
      int px, py;
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(s) / steps);
      pixel(p.x(), p.y(), px, py);
      img.Set(px, py, {90, 90, 90});
    }
  }
  // Polylines in colour `col`, `half` pixels either side of the line (plans thin, tracks 3 px).
  const auto polyline = [&](const std::vector<Eigen::Vector2d>& pts, std::array<std::uint8_t, 3> col, int half) {
    for (std::size_t k = 1; k < pts.size(); ++k) {
      const int steps = std::max(1, static_cast<int>((pts[k] - pts[k - 1]).norm() / (0.3 * mpp)));
      for (int s = 0; s <= steps; ++s) {
        const Eigen::Vector2d p = pts[k - 1] + (pts[k] - pts[k - 1]) * (static_cast<double>(s) / steps);
        int px, py;
        pixel(p.x(), p.y(), px, py);
        for (int dy = -half; dy <= half; ++dy) {
          for (int dx = -half; dx <= half; ++dx) img.Set(px + dx, py + dy, col);
        }
      }
    }
  };
  for (std::size_t t = 0; t < o.paths.size(); ++t) polyline(o.paths[t].points, kTrack[t % kTrack.size()], 0);
  for (std::size_t t = 0; t < o.trajectories.size(); ++t) polyline(o.trajectories[t].points, kTrack[t % kTrack.size()], 1);
  for (const Eigen::Vector2d& m : o.marks) {
    for (double a = 0; a < 6.2832; a += 0.05) {
      for (double r : {0.9, 1.0, 1.1}) {
        int px, py;
        pixel(m.x() + r * std::cos(a), m.y() + r * std::sin(a), px, py);
        img.Set(px, py, {0, 0, 0});
      }
    }
  }
  const auto squares = [&](const std::vector<Eigen::Vector2d>& at, double half_m, std::array<std::uint8_t, 3> col) {
    for (const Eigen::Vector2d& p : at) {
      int cx, cy;
      pixel(p.x(), p.y(), cx, cy);
      const int h = std::max(1, static_cast<int>(half_m / mpp));
      for (int dy = -h; dy <= h; ++dy) {
        for (int dx = -h; dx <= h; ++dx) img.Set(cx + dx, cy + dy, col);
      }
    }
  };
  squares(o.points, 0.4, {20, 20, 20});
  squares(o.goals, 0.7, {230, 0, 0});
  // Start poses: a dot and a short heading tick.
  for (const Pose2& s : world.spawns) {
    for (double d = 0; d <= 1.2; d += mpp * 0.5) {
      int px, py;
      pixel(s.x + d * std::cos(s.yaw), s.y + d * std::sin(s.yaw), px, py);
      img.Set(px, py, {0, 0, 0});
    }
    for (double y = -0.3; y <= 0.3; y += mpp * 0.5) {
      for (double x = -0.3; x <= 0.3; x += mpp * 0.5) {
        int px, py;
        pixel(s.x + x, s.y + y, px, py);
        img.Set(px, py, {255, 200, 0});
      }
    }
  }
  return img;
}

Image RenderRangeImage(const Scan& scan, double max_range_m, int row_scale) {
  Image img;
  img.width = scan.cols;
  img.height = scan.rows * row_scale;
  img.rgb.assign(static_cast<std::size_t>(img.width) * img.height * 3, 0);
  for (int r = 0; r < scan.rows; ++r) {
    for (int c = 0; c < scan.cols; ++c) {
      const float d = scan.range[scan.Index(r, c)];
      std::array<std::uint8_t, 3> col = {0, 0, 0};
      if (d > 0) {
        // A perceptual-ish ramp: near yellow, mid red, far blue.
        const double t = std::sqrt(std::clamp(d / max_range_m, 0.0, 1.0));
        col = {static_cast<std::uint8_t>(255 * (1 - t)), static_cast<std::uint8_t>(220 * std::max(0.0, 1 - 2 * t)),
               static_cast<std::uint8_t>(255 * t)};
      }
      for (int k = 0; k < row_scale; ++k) img.Set(c, r * row_scale + k, col);
    }
  }
  return img;
}

Result<void> WritePng(const std::string& path, const Image& img) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "wb"), &std::fclose);
  if (!f) return Error{path + ": cannot create the file"};
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    return Error{"libpng: out of memory"};
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return Error{path + ": PNG write failed"};
  }
  png_init_io(png, f.get());
  png_set_IHDR(png, info, static_cast<png_uint_32>(img.width), static_cast<png_uint_32>(img.height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y) {
    png_write_row(png, const_cast<png_bytep>(&img.rgb[static_cast<std::size_t>(y) * img.width * 3]));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return Ok();
}

Result<void> WritePcd(const std::string& path, const Scan& scan) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "wb"), &std::fclose);
  if (!f) return Error{path + ": cannot create the file"};
  const std::size_t n = static_cast<std::size_t>(scan.rows) * scan.cols;
  std::fprintf(f.get(),
               "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z intensity ring column time\n"
               "SIZE 4 4 4 4 2 2 4\nTYPE F F F F U U F\nCOUNT 1 1 1 1 1 1 1\nWIDTH %d\nHEIGHT %d\n"
               "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS %zu\nDATA binary\n",
               scan.cols, scan.rows, n);
  for (int r = 0; r < scan.rows; ++r) {
    for (int c = 0; c < scan.cols; ++c) {
      const std::size_t i = scan.Index(r, c);
      unsigned char rec[22];
      const float xyz[3] = {scan.xyz[i].x(), scan.xyz[i].y(), scan.xyz[i].z()};
      std::memcpy(rec, xyz, 12);
      std::memcpy(rec + 12, &scan.intensity[i], 4);
      const std::uint16_t ring = static_cast<std::uint16_t>(r), col = static_cast<std::uint16_t>(c);
      std::memcpy(rec + 16, &ring, 2);
      std::memcpy(rec + 18, &col, 2);
      if (std::fwrite(rec, 1, 20, f.get()) != 20 || std::fwrite(&scan.column_time[c], 4, 1, f.get()) != 1) {
        return Error{path + ": write failed"};
      }
    }
  }
  return Ok();
}

}  // namespace cairn::sim
