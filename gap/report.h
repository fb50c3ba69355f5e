// The gap diagnosis's report: report.md with its figures (PNG through gnuplot when installed) and diagnosis.json.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "gap/diagnose.h"

namespace stalklab::gap {

struct ReportInputs {
  const Dataset* data = nullptr;
  const Surrogate* surrogate = nullptr;
  const Diagnosis* diagnosis = nullptr;
  std::string protocol;                    // SimProtocol::describe()
  std::string resolution;                  // which particle size the diagnosis used, in words
  double wall_s = 0.0;
  // Measured against simulated curves, before (base, recalibrated) and after (with the winner), for a few
  // samples: each entry one sample's three curves (after may be empty).
  struct CurveTriple {
    std::string sample;
    Curve measured, before, after;
  };
  std::vector<CurveTriple> curves;
};

// Writes OUT/report.md, OUT/diagnosis.json and the figures; returns the files written.
std::vector<std::filesystem::path> write_report(const ReportInputs& in, const std::filesystem::path& out);

}  // namespace stalklab::gap
