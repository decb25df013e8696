// The compaction band from crush heights (paper Fig. 13, 12c, 14, 15): where it lies, how wide
// it is, when it started, where it nucleated and in which order it grew.
//
// Definition (documented in docs/ANALYSIS.md and tested on a planted band):
//  1. histogram of crush heights z in bins of one mean diameter D, from z = 0 to the top;
//  2. the band is the contiguous run of bins around the fullest bin whose counts are at least
//     `fraction` x the fullest count; each limit is then moved into the next bin outside by the
//     share of a bin that that bin's excess over the background holds, relative to the band's
//     mean excess (background = mean count of the bins not next to the band). For a layer of
//     uniform crush density this puts the limits at the layer's edges, not on the bin grid;
//  3. centre = mean z of the crushes inside the limits; share = inside / all crushes considered;
//  4. onset: the first crush i such that at least `onset_share` of crushes i .. i+W-1 lie in the
//     band (W = onset_window); share_after_onset counts crushes from i on;
//  5. nucleus: median x, y, z of the first `nucleus_count` crushes inside the band from the
//     onset on (the median, so a few scattered early crushes do not pull it);
//     growth: every band crush from the onset on with its x-y distance from the nucleus;
//  6. the paper's measure (§6.1: "after point B ... more than 99 % ... in a band approximately
//     5 mean diameters wide"), with the onset as point B: the share of crushes from the onset on
//     inside a slab 5 bins (5 D) wide centred on the band, and the width of the narrowest slab
//     that holds 99 % of them.
#pragma once
#include <cstddef>
#include <vector>

#include "crushes.h"
#include "stats.h"

namespace dem::analysis {

struct BandOptions {
  double bin = 0.003;        // [m] histogram bin, one mean diameter
  double z_top = 0.072;      // [m] top of the histogram (initial platen height)
  double fraction = 0.25;    // of the fullest bin, for the band's edges
  std::size_t onset_window = 20;
  double onset_share = 0.8;
  std::size_t nucleus_count = 10;
};

struct GrowthPoint {
  std::size_t order = 0;   // 0 = first band crush after onset
  CrushPoint crush;
  double r_xy = 0;         // [m] distance from the nucleus in the x-y plane
};

struct Band {
  bool found = false;
  Histogram hist;          // crush counts per bin of z
  double lo = 0, hi = 0;   // [m] band limits
  double centre = 0;       // [m]
  double width = 0;        // [m]
  std::size_t inside = 0, total = 0;
  double share = 0;        // inside / total
  bool onset_found = false;
  double onset_strain = 0;
  std::size_t onset_index = 0;     // into the crushes given
  double share_after_onset = 0;
  double share_after_onset_5d = 0;  // from the onset on, inside centre +- 2.5 bins
  double width99_after_onset = 0;   // [m] narrowest slab with 99 % of the crushes from the onset on
  double nucleus_x = 0, nucleus_y = 0, nucleus_z = 0;  // [m]
  double nucleus_strain = 0;       // strain of the last crush used for the nucleus
  double background = 0;           // mean crushes per bin outside the band
  std::vector<GrowthPoint> growth;
  bool contains(double z) const { return found && z >= lo && z <= hi; }
};

// `crushes` in the order they happened.
Band find_band(const std::vector<CrushPoint>& crushes, const BandOptions& opt);

}  // namespace dem::analysis
