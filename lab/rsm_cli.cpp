#include "lab/rsm_cli.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "lab/design_table.h"
#include "lab/rsm.h"

namespace stalklab::lab {

int run_rsm(const RsmCliOptions& options, std::ostream& out, std::ostream& err) {
  const std::string& file = options.file;
  try {
    ModelKind kind{};
    try {
      kind = parse_model_kind(options.model);
    } catch (const RsmError& e) {
      err << "--model: " << e.what() << "\n";
      return kRsmExitBadInput;
    }
    const DesignTable table = read_design_table(file);
    const std::vector<double>& y_column = table.column(options.response, "--response");
    if (options.factors.empty()) {
      err << file << ": --factors: no factor columns given; valid columns: " << table.column_list() << "\n";
      return kRsmExitBadInput;
    }
    for (std::size_t i = 0; i < options.factors.size(); ++i) {
      const std::string& f = options.factors[i];
      table.column_index(f, "--factors");
      if (f == options.response) {
        err << file << ": --factors: column '" << f << "' is also the --response\n";
        return kRsmExitBadInput;
      }
      for (std::size_t j = 0; j < i; ++j)
        if (options.factors[j] == f) {
          err << file << ": --factors: column '" << f << "' is given twice\n";
          return kRsmExitBadInput;
        }
    }
    const auto n = static_cast<Eigen::Index>(table.num_rows());
    if (n == 0) {
      err << file << ": no data rows after the header\n";
      return kRsmExitBadInput;
    }
    Eigen::MatrixXd x(n, static_cast<Eigen::Index>(options.factors.size()));
    for (std::size_t c = 0; c < options.factors.size(); ++c) {
      const auto& col = table.column(options.factors[c]);
      for (Eigen::Index r = 0; r < n; ++r) x(r, static_cast<Eigen::Index>(c)) = col[static_cast<std::size_t>(r)];
    }
    const Eigen::VectorXd y = Eigen::Map<const Eigen::VectorXd>(y_column.data(), n);
    FitOptions fit;
    fit.response_name = options.response;
    const ResponseSurface surface = fit_response_surface(x, y, options.factors, kind, fit);
    if (options.json) {
      nlohmann::ordered_json j = surface.to_json();
      j["file"] = file;
      // Column names come from the file as bytes (a Latin-1 export's "°C"): bytes that are not UTF-8 are written
      // as U+FFFD; dump() threw json's type_error 316 on them, out of run_rsm.
      out << j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) << "\n";
    } else {
      out << file << "\n";
      print_response_surface(out, surface);
    }
    return kRsmExitOk;
  } catch (const DesignTableError& e) {
    err << e.what() << "\n";
  } catch (const RsmError& e) {
    err << file << ": " << e.what() << "\n";
  }
  return kRsmExitBadInput;
}

}  // namespace stalklab::lab
