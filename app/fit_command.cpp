// gearshift fit FILE.csv --x COL --y COL [--segments A..B] [--min-length L]
//               [--shape linear|cubic] [--json]
// Free-knot least-squares fits of any two columns of a numeric CSV file, one
// per segment count, and the count the information criterion chooses
// (docs/fitting.md).
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/fit/curve_fit.hpp"
#include "gearshift/fit/piecewise_linear_fit.hpp"
#include "gearshift/io/csv_table.hpp"

namespace gearshift::app {
namespace {

struct FitArgs {
  std::string file;
  std::string x_column;
  std::string y_column;
  std::string segments{"1..12"};
  double min_length{0.0};
  std::string shape{"linear"};
  bool json{false};
};

bool parse_count(const std::string& text, std::size_t& value) {
  if (text.empty() || text.size() > 6 ||
      text.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  value = std::stoul(text);
  return true;
}

// "A..B" or "N".
void parse_segments(const std::string& text, fit::FitOptions& options) {
  const auto fail = [&text]() {
    throw InputError("--segments", fmt::format("expected A..B or N with 1 <= A <= B <= {} "
                                               "(e.g. 1..12), got '{}'",
                                               fit::kMaxCurveFitSegments, text));
  };
  std::size_t low = 0;
  std::size_t high = 0;
  const auto dots = text.find("..");
  if (dots == std::string::npos) {
    if (!parse_count(text, low)) {
      fail();
    }
    high = low;
  } else if (!parse_count(text.substr(0, dots), low) || !parse_count(text.substr(dots + 2), high)) {
    fail();
  }
  if (low < 1 || high < low || high > fit::kMaxCurveFitSegments) {
    fail();
  }
  options.min_segments = low;
  options.max_segments = high;
}

std::string knot_list(const fit::CurveFitRow& row) {
  std::string text;
  for (std::size_t k = 0; k < row.knots_x.size(); ++k) {
    text += fmt::format("{}({:.6g}, {:.6g})", k == 0 ? "" : " ", row.knots_x[k], row.knots_y[k]);
  }
  return text;
}

int run_fit(const FitArgs& args) {
  fit::FitOptions options;
  parse_segments(args.segments, options);
  if (!std::isfinite(args.min_length) || args.min_length < 0.0) {
    throw InputError("--min-length", fmt::format("expected a finite length >= 0 in the x "
                                                 "column's units, got {}",
                                                 args.min_length));
  }
  options.min_segment_length = args.min_length;
  if (args.shape != "linear" && args.shape != "cubic") {
    throw InputError("--shape", fmt::format("expected linear or cubic, got '{}'", args.shape));
  }
  const io::CsvTable table = io::read_numeric_csv(args.file, &g_stop_requested);
  const std::vector<double>& x = table.column(args.x_column, "--x");
  const std::vector<double>& y = table.column(args.y_column, "--y");
  if (x.size() < 2) {
    throw InputError(args.file,
                     fmt::format("{} data row(s): expected at least 2 to fit", x.size()));
  }
  const fit::CurveFit result = fit::fit_curve(
      x, y, options,
      args.shape == "linear" ? fit::CurveShape::Linear : fit::CurveShape::MonotoneCubic,
      &g_stop_requested);
  const std::vector<fit::CurveFitRow>& rows = result.fits;
  const std::size_t chosen = result.chosen;
  const double noise_sigma = result.noise_sigma;

  if (args.json) {
    nlohmann::json out;
    out["file"] = args.file;
    out["x"] = args.x_column;
    out["y"] = args.y_column;
    out["points"] = x.size();
    out["shape"] = args.shape;
    out["min_length"] = args.min_length;
    out["noise_sigma"] = noise_sigma;
    out["chosen_segments"] = rows[chosen].segments;
    nlohmann::json fits = nlohmann::json::array();
    for (const fit::CurveFitRow& row : rows) {
      nlohmann::json f;
      f["segments"] = row.segments;
      f["sse"] = row.sse;
      f[args.shape == "linear" ? "sse_before_polish" : "sse_linear_knots"] = row.sse_start;
      f["criterion"] = row.criterion;
      f["knots_x"] = row.knots_x;
      f["knots_y"] = row.knots_y;
      fits.push_back(std::move(f));
    }
    out["fits"] = std::move(fits);
    std::puts(out.dump(2).c_str());
    std::fflush(stdout);
    return kExitOk;
  }

  fmt::print("gearshift fit: {} ({} rows), y = {} over x = {}, {} shape\n", args.file, x.size(),
             args.y_column, args.x_column,
             args.shape == "linear" ? "piecewise-linear" : "monotone-cubic");
  fmt::print(
      "noise sigma {:.4g} (difference estimate); criterion SSE/sigma^2 + (3 K - 1) ln n; "
      "min segment length {:g}\n\n",
      noise_sigma, args.min_length);
  fmt::print("    {:>8} {:>14} {:>12}  {}\n", "segments", "sse", "criterion", "knots (x, y)");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const fit::CurveFitRow& row = rows[i];
    fmt::print("  {} {:>8} {:>14.6g} {:>12.6g}  {}\n", i == chosen ? '*' : ' ', row.segments,
               row.sse, row.criterion, knot_list(row));
  }
  fmt::print("\nchosen: {} segments (*)\n", rows[chosen].segments);
  std::fflush(stdout);
  return kExitOk;
}

}  // namespace

void add_fit_command(CLI::App& parent, Action& action) {
  auto args = std::make_shared<FitArgs>();
  CLI::App* cmd = parent.add_subcommand(
      "fit",
      "Fit y over x of a numeric CSV file by continuous piecewise-linear (or monotone cubic) "
      "least squares with free knots, for every segment count (docs/fitting.md).");
  cmd->add_option("file", args->file, "CSV file: one header row, numeric rows, '#' comments")
      ->required();
  cmd->add_option("--x", args->x_column, "Column for the abscissa")->required();
  cmd->add_option("--y", args->y_column, "Column for the fitted values")->required();
  cmd->add_option("--segments", args->segments, "Segment counts to fit, A..B or N")
      ->default_str(args->segments);
  cmd->add_option("--min-length", args->min_length,
                  "Shortest segment, in the x column's units (0: any)")
      ->default_str("0");
  cmd->add_option("--shape", args->shape,
                  "linear (knots joined by lines) or cubic (monotone "
                  "Fritsch-Carlson cubic through the knots)")
      ->default_str(args->shape);
  cmd->add_flag("--json", args->json, "Print one JSON object on stdout instead of the table");
  cmd->callback([args, &action]() { action = [args]() { return run_fit(*args); }; });
}

}  // namespace gearshift::app
