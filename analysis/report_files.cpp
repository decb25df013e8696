// Report -> files: the CSV tables first (the data every figure is drawn from), then
// summary.json and summary.txt, then the figures, each drawn by gnuplot from its own script.
#include "report_files.h"

#include <filesystem>

#include "gnuplot.h"
#include "report_parts.h"

namespace dem::analysis {
namespace {

// Writes gnuplot/NAME.gp and runs it; false unless both NAME.png and NAME.svg came out.
bool draw(const report::Figure& fig, report::Folder& f) {
  const std::string script = "gnuplot/" + fig.name + ".gp";
  f.write(script, plot::gnuplot_two_terminals(fig.name, fig.body, fig.name == "fabric" ? 1200 : 900,
                                                    fig.name == "crush_heights" ? 800 : 650));  // its key is below
  bool ok = plot::run_gnuplot(f.dir(), script, "gnuplot/" + fig.name + ".log");
  for (const char* ext : {".png", ".svg"}) {
    std::error_code ec;
    auto p = std::filesystem::path(f.dir()) / (fig.name + ext);
    if (ok && std::filesystem::file_size(p, ec) > 0 && !ec) f.written.push_back(fig.name + ext);
    else ok = false;
  }
  return ok;
}

}  // namespace

WrittenFiles write_report(const Report& r, const AnalyzeOptions& opt, const std::string& dir,
                          bool plots) {
  report::Folder f(dir);
  WrittenFiles out;
  report::write_tables(r, f);
  f.write("summary.json", report::summary_json(r, opt));
  f.write("summary.txt", report::summary_text(r, opt));
  if (plots && !plot::gnuplot_available()) {
    out.notes.push_back("gnuplot not found: wrote the CSV tables and summaries but no plots "
                        "(install gnuplot-nox, see scripts/install-deps)");
  } else if (plots) {
    const std::vector<report::Figure> figs = report::figure_scripts(r, opt);
    bool all_ok = true;
    for (const auto& fig : figs)
      if (!draw(fig, f)) {
        all_ok = false;
        out.notes.push_back("gnuplot failed on gnuplot/" + fig.name + ".gp (see gnuplot/" + fig.name + ".log)");
      }
    out.plots_drawn = all_ok && !figs.empty();
  }
  out.files = f.written;
  return out;
}

}  // namespace dem::analysis
