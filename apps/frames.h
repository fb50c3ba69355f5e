// `--frames N` / `--frame-every-mm X` and the look of the frames, shared by every run command: a FrameRecorder
// (render/frame_recorder.h) fed from the protocol's per-step observer.
#pragma once

#include <memory>
#include <string>

#include "lab/loading.h"
#include "render/frame_recorder.h"

namespace stalklab::app {

struct FrameOptions {
  int frames = 0;                  // > 0: this many frames evenly over the stroke
  double every_mm = 0.0;           // > 0: one frame per this much tool travel [mm]
  std::string camera = "side";     // side | end | iso | follow
  std::string color_by = "group";  // group | damage | stress | speed
  bool cutaway = false;
  int width = 1280, height = 720;  // [px]
  bool enabled() const { return frames > 0 || every_mm > 0.0; }
};

// The recorder the options ask for, or null when they ask for none: `--frames N` spread over `run_length` (tool
// travel [m], or the run's duration [s] when `over_time`), `--frame-every-mm X` over the tool travel. Refuses both
// at once; says when rendering is unavailable (snapshots and ParaView files are still written).
std::unique_ptr<render::FrameRecorder> make_frame_recorder(const std::string& out, const FrameOptions& opt,
                                                           double run_length, bool over_time);

// Frames of one run into OUT (frames/, snapshots/, vtk/). Inactive when the options ask for none.
class RunFrames {
 public:
  RunFrames(const std::string& out, const FrameOptions& opt, double stroke_m, std::string label);
  lab::StepObserver observer();    // empty when inactive
  void finish();                   // writes the series and the movie; prints where
 private:
  std::unique_ptr<render::FrameRecorder> recorder_;
  std::string label_;
};

}  // namespace stalklab::app
