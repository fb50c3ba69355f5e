#include "render/render_run.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include "render/camera.h"
#include "render/contact_sheet.h"
#include "render/file_util.h"
#include "render/renderer.h"
#include "render/snapshot.h"
#include "render/video.h"
#include "render/vtk_export.h"

namespace stalklab::render {
namespace fs = std::filesystem;

namespace {

std::string frame_name(int k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%04d", k);
  return buf;
}

}  // namespace

int render_run_dir(const fs::path& run_dir, const RenderRunOptions& options, std::FILE* log, std::FILE* err) {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    options.settings.validate();
    if (options.every < 1) throw std::invalid_argument("every = " + std::to_string(options.every) + ": must be >= 1");
    if (options.fps < 1 || options.fps > 120)
      throw std::invalid_argument("fps = " + std::to_string(options.fps) + ": must be in 1..120");
  } catch (const std::invalid_argument& e) {
    std::fprintf(err, "render: %s\n", e.what());
    return 1;
  }
  if (!fs::is_directory(run_dir)) {
    std::fprintf(err, "render: %s is not a folder (give the output folder of a run made with --frames N or "
                      "--frame-every-mm X)\n", run_dir.string().c_str());
    return 1;
  }
  const std::vector<fs::path> snaps = list_snapshots(run_dir);
  if (snaps.empty()) {
    std::fprintf(err, "render: no snapshots in %s (runs save snap_NNNN.bin there when given --frames N or "
                      "--frame-every-mm X)\n", (run_dir / "snapshots").string().c_str());
    return 1;
  }
  if (!rendering_available()) {
    std::fprintf(err, "render: %s\n", rendering_unavailable_reason().c_str());
    return 1;
  }
  const std::string tag = options.tag.empty() ? settings_tag(options.settings) : options.tag;
  const fs::path out = options.out.empty() ? run_dir / ("frames_" + tag) : options.out;
  try {
    ensure_directory(out);
    Renderer renderer;
    RenderSettings settings = options.settings;
    std::unique_ptr<VtkSeries> vtk;
    if (options.vtk) vtk = std::make_unique<VtkSeries>(out / "vtk");
    std::string csv = "frame,time_s,tool_travel_m,snapshot\n";
    const bool terminal = ::isatty(::fileno(log)) == 1;
    int k = 0;
    for (std::size_t i = 0; i < snaps.size(); i += static_cast<std::size_t>(options.every), ++k) {
      const Snapshot s = load_snapshot(snaps[i]);
      if (k == 0) settings = lock_framing(settings, s);
      write_png(renderer.render(s, settings), out / (frame_name(k) + ".png"));
      if (vtk) vtk->add(s, frame_name(k));
      char row[512];
      std::snprintf(row, sizeof row, "%d,%.9g,%.9g,%s\n", k, s.time_s, s.tool_travel_m,
                    snaps[i].filename().string().c_str());
      csv += row;
      // On a terminal the line is rewritten in place; in a log file or pipe, one line every tenth of the frames.
      const std::size_t total =
          (snaps.size() + static_cast<std::size_t>(options.every) - 1) / static_cast<std::size_t>(options.every);
      const bool tenth = (static_cast<std::size_t>(k + 1) * 10) / total != (static_cast<std::size_t>(k) * 10) / total;
      if (terminal || tenth || k == 0)
        std::fprintf(log, "%s  render: frame %d of %zu  (t = %.3f ms, travel %.3f mm)%s", terminal ? "\r" : "", k + 1,
                     total, s.time_s * 1e3, s.tool_travel_m * 1e3, terminal ? "   " : "\n");
      std::fflush(log);
    }
    if (terminal) std::fprintf(log, "\n");
    write_file_atomic(out / "frames.csv", csv);
    if (vtk) vtk->finish();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(log, "rendered %d frames (%d x %d px, camera %s, colour by %s%s) into %s in %.1f s\n", k,
                 settings.width, settings.height, to_string(settings.camera), to_string(settings.color_by),
                 settings.cutaway ? ", cut-away" : "", out.string().c_str(), wall);
    if (options.movie && k >= 2) {
      const MovieResult m = encode_movie(out, "frame_%04d.png", out / "movie.mp4", options.fps);
      std::fprintf(log, "%s\n", m.message.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(log, "\n");
    std::fprintf(err, "render: %s\n", e.what());
    return 1;
  }
  return 0;
}

fs::path snapshot_at_travel(const fs::path& run_dir, double travel_m) {
  const std::vector<fs::path> snaps = list_snapshots(run_dir);
  if (snaps.empty())
    throw std::runtime_error("no snapshots in " + (run_dir / "snapshots").string() +
                             " (runs save them when given --frames N or --frame-every-mm X)");
  fs::path best;
  double best_gap = std::numeric_limits<double>::infinity();
  for (const fs::path& p : snaps) {
    const double gap = std::abs(read_snapshot_info(p).tool_travel_m - travel_m);
    if (gap < best_gap) {
      best_gap = gap;
      best = p;
    }
  }
  return best;
}

Image contact_sheet_at_travel(const std::vector<fs::path>& run_dirs, const CompareSheetOptions& options) {
  if (run_dirs.empty()) throw std::invalid_argument("contact sheet: no runs given");
  if (!options.labels.empty() && options.labels.size() != run_dirs.size())
    throw std::invalid_argument("contact sheet: " + std::to_string(options.labels.size()) + " labels for " +
                                std::to_string(run_dirs.size()) + " runs (give one per run, or none)");
  options.settings.validate();
  if (!rendering_available()) throw std::runtime_error(rendering_unavailable_reason());
  std::vector<Snapshot> snaps;
  for (const fs::path& dir : run_dirs) snaps.push_back(load_snapshot(snapshot_at_travel(dir, options.travel_m)));
  RenderSettings settings = options.settings;
  if (options.common_framing && settings.frame_box.empty() && settings.camera != CameraPreset::kFree &&
      settings.camera != CameraPreset::kFollow) {
    for (const Snapshot& s : snaps) settings.frame_box.expand(framing_box(s, options.settings));
  }
  Renderer renderer;
  std::vector<Image> tiles;
  std::vector<std::string> labels;
  for (std::size_t k = 0; k < snaps.size(); ++k) {
    tiles.push_back(renderer.render(snaps[k], settings));
    char travel[64];
    std::snprintf(travel, sizeof travel, " (%.2f mm)", snaps[k].tool_travel_m * 1e3);
    const std::string name =
        options.labels.empty() ? run_dirs[k].filename().string() : options.labels[k];
    labels.push_back(name + travel);
  }
  ContactSheetOptions sheet;
  sheet.columns = options.columns;
  if (options.title.empty()) {
    char title[64];
    std::snprintf(title, sizeof title, "tool travel %.2f mm", options.travel_m * 1e3);
    sheet.title = title;
  } else {
    sheet.title = options.title;
  }
  return contact_sheet(tiles, labels, sheet);
}

}  // namespace stalklab::render
