#include "apps/frames.h"

#include <cstdio>

#include "render/renderer.h"
#include "render/snapshot.h"

namespace stalklab::app {

std::unique_ptr<render::FrameRecorder> make_frame_recorder(const std::string& out, const FrameOptions& opt,
                                                           double run_length, bool over_time) {
  if (!opt.enabled()) return nullptr;
  if (opt.frames > 0 && opt.every_mm > 0.0)
    throw std::invalid_argument("--frames and --frame-every-mm: give one of them, not both");
  render::RenderSettings look;
  look.camera = render::parse_camera_preset(opt.camera);
  look.color_by = render::parse_color_by(opt.color_by);
  look.cutaway = opt.cutaway;
  look.width = opt.width;
  look.height = opt.height;
  look.validate();
  const render::FrameSchedule schedule =
      opt.frames > 0 ? (over_time ? render::FrameSchedule::frames_over_time(opt.frames, run_length)
                                  : render::FrameSchedule::frames_over_travel(opt.frames, run_length))
                     : render::FrameSchedule::every_travel(opt.every_mm * 1e-3);
  auto recorder = std::make_unique<render::FrameRecorder>(out, schedule, look);
  if (!render::rendering_available())
    std::printf("frames: %s; writing snapshots and ParaView files only\n", render::rendering_unavailable_reason().c_str());
  return recorder;
}

RunFrames::RunFrames(const std::string& out, const FrameOptions& opt, double stroke_m, std::string label)
    : recorder_(make_frame_recorder(out, opt, stroke_m, false)), label_(std::move(label)) {}

lab::StepObserver RunFrames::observer() {
  if (!recorder_) return {};
  render::FrameRecorder* rec = recorder_.get();
  const std::string label = label_;
  return [rec, label](const dem::Simulation& sim, double t, double travel, bool last) {
    if (!rec->due(t, travel, last)) return;
    render::SnapshotOptions so;
    so.label = label;
    so.tool_travel_m = travel;
    rec->capture(render::make_snapshot(sim, so));
  };
}

void RunFrames::finish() {
  if (!recorder_) return;
  std::printf("%s\n", recorder_->finish().describe().c_str());
}

}  // namespace stalklab::app
