// The crushing front (paper Fig. 7, Eq. 2 and 3): mean crush height per strain interval and a
// straight line z(strain) fitted to the crushes after a start strain. Its slope dz/d(strain) [m]
// becomes a velocity dz/dt = slope * v_platen / H0 [m/s] and a multiple of the platen speed;
// Olsson's Eq. 3 predicts that multiple from the porosity before and after the front.
// A sample crushing from both platens has two fronts; fit_half_front fits each one alone.
#pragma once
#include <cstddef>
#include <limits>
#include <vector>

#include "crushes.h"
#include "stats.h"

namespace dem::analysis {

struct MeanHeight {
  double strain_lo = 0, strain_hi = 0;
  double mean_z = 0;      // [m]
  std::size_t crushes = 0;
  double strain_mid() const { return 0.5 * (strain_lo + strain_hi); }
};
// Mean z of the crushes in consecutive strain intervals of width `bin`, from strain 0; empty
// intervals are left out.
std::vector<MeanHeight> mean_height_per_interval(const std::vector<CrushPoint>& c, double bin);

struct FrontOptions {
  // Fit crushes with strain >= start; NaN (the default): a third of the run's largest strain,
  // the paper's 0.05 for its runs to 0.15, and inside a short run's range too.
  double start = std::numeric_limits<double>::quiet_NaN();
  double end = std::numeric_limits<double>::infinity();
};

struct Front {
  bool ok = false;
  LinearFit fit;               // z [m] = intercept + slope * strain, fitted to every crush in the window
  double strain_from = 0, strain_to = 0;  // the crushes actually fitted span this
  double dz_dstrain = 0;       // [m]
  double dz_dt = 0;            // [m/s], needs H0 and v_platen
  double ratio_to_platen = 0;  // dz_dt / v_platen = dz_dstrain / H0
  // Olsson Eq. 3, porosity at strain_from (before) and strain_to (after); NaN without porosity
  double porosity_before = std::numeric_limits<double>::quiet_NaN();
  double porosity_after = std::numeric_limits<double>::quiet_NaN();
  double olsson_ratio = std::numeric_limits<double>::quiet_NaN();
};

// macro_strain/macro_porosity: the porosity table (ascending strain); may be empty.
Front fit_front(const std::vector<CrushPoint>& c, const FrontOptions& opt, double H0, double v_platen,
                const std::vector<double>& macro_strain, const std::vector<double>& macro_porosity);

// The half of the sample a front grows from: below or above half the current height
// H = H0 (1 - strain), i.e. nearer the bottom or nearer the top platen when the crush happened.
enum class Half { lower, upper };

struct HalfFront {
  bool found = false;                    // a fit over at least 2 strain intervals
  Front front;                           // z against strain, fitted as for all crushes
  std::vector<MeanHeight> mean_heights;  // this half's crushes in the fit window
  // Away from the front's own platen, so that both fronts compare with the paper's single one:
  // the growth of z for the lower front, of H - z for the upper one (the top platen moves).
  double away_dz_dstrain = 0;            // [m]
  double away_dz_dt = 0;                 // [m/s]
  double away_ratio_to_platen = 0;
};

// The front of one half: the crushes in it, fitted with fit_front; `bin` as for
// mean_height_per_interval. Not found without H0.
HalfFront fit_half_front(const std::vector<CrushPoint>& c, Half half, const FrontOptions& opt, double bin,
                         double H0, double v_platen, const std::vector<double>& macro_strain,
                         const std::vector<double>& macro_porosity);

// (1 - phi_after) / (phi_before - phi_after); NaN when phi_before <= phi_after.
double olsson_ratio(double phi_before, double phi_after);

}  // namespace dem::analysis
