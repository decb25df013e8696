// [crushing]: parsing and the checks against the sample. Built in every configuration, so that
// a dem-sim without crushing still validates a scene's keys before refusing to build the effect.
#include "effects/crushing/crushing_settings.h"

#include <cmath>

#include "core/number_text.h"
#include "scene/toml_reader.h"

namespace dem {

namespace {
// The fragments mode's comminution radius may be at most this far below the largest radius:
// 5 generations, 8^5 = 32768 particles from one grain (the paper's 2 mm and 0.25 mm: 3).
constexpr double kMaxFragmentGenerationsRatio = 32;
}  // namespace

const char* crush_mode_name(CrushMode m) {
  switch (m) {
    case CrushMode::remove: return "remove";
    case CrushMode::fragments: return "fragments";
    case CrushMode::soften: return "soften";
  }
  return "unknown";
}

const char* soften_divides_name(SoftenDivides d) {
  return d == SoftenDivides::ball ? "ball" : "contact";
}

double CrushingSettings::soften_ball_divisor() const {
  // In series with an intact body of stiffness k: (k/d) k / (k/d + k) = k / (d + 1), which is
  // (k/2) / f for d = 2 f - 1.
  return soften_divides == SoftenDivides::ball ? soften_factor : 2 * soften_factor - 1;
}

std::shared_ptr<const EffectSettings> parse_crushing(TomlReader& t) {
  auto c = std::make_shared<CrushingSettings>();
  const auto mode = t.string("mode");
  if (!mode) t.fail("mode", "missing (\"remove\", \"fragments\" or \"soften\")");
  if (*mode == "remove") c->mode = CrushMode::remove;
  else if (*mode == "fragments") c->mode = CrushMode::fragments;
  else if (*mode == "soften") c->mode = CrushMode::soften;
  else t.fail("mode", "expected \"remove\", \"fragments\" or \"soften\", got \"" + *mode + "\"");
  c->strength = t.positive("strength_Pa", t.required_number("strength_Pa"));
  if (auto m = t.number("weibull_modulus")) {
    c->weibull_modulus = t.positive("weibull_modulus", *m);
    if (!t.has("weibull_reference_diameter_m"))
      t.fail("weibull_reference_diameter_m", "missing (the Weibull size effect needs D0 with weibull_modulus)");
    c->weibull_reference_diameter =
        t.positive("weibull_reference_diameter_m", t.required_number("weibull_reference_diameter_m"));
  } else if (t.has("weibull_reference_diameter_m")) {
    t.fail("weibull_reference_diameter_m", "given without weibull_modulus (uniform strength has no size effect)");
  }
  if (t.has("soften_factor")) {
    if (c->mode != CrushMode::soften) t.fail("soften_factor", "only for mode = \"soften\"");
    c->soften_factor = t.required_number("soften_factor");
    if (!(c->soften_factor > 1)) t.fail("soften_factor", "must be > 1 (kn and ks are divided by it)");
  } else if (c->mode == CrushMode::soften) {
    t.fail("soften_factor", "missing (the paper divides kn and ks by 2)");
  }
  if (auto d = t.string("soften_divides")) {
    if (c->mode != CrushMode::soften) t.fail("soften_divides", "only for mode = \"soften\"");
    if (*d == "ball") c->soften_divides = SoftenDivides::ball;
    else if (*d == "contact") c->soften_divides = SoftenDivides::contact;
    else t.fail("soften_divides", "expected \"ball\" or \"contact\", got \"" + *d + "\"");
  }
  if (auto b = t.string("soften_bonds")) {
    if (c->mode != CrushMode::soften) t.fail("soften_bonds", "only for mode = \"soften\"");
    if (*b == "delete") c->soften_keeps_bonds = false;
    else if (*b == "keep") c->soften_keeps_bonds = true;
    else t.fail("soften_bonds", "expected \"delete\" or \"keep\", got \"" + *b + "\"");
  }
  if (t.has("comminution_radius_m"))
    c->comminution_radius = t.non_negative("comminution_radius_m", t.required_number("comminution_radius_m"));
  else if (c->mode == CrushMode::fragments)
    t.fail("comminution_radius_m", "missing (fragments mode needs a comminution limit; the paper's is 0.25e-3)");
  if (c->mode == CrushMode::fragments && !(c->comminution_radius > 0))
    t.fail("comminution_radius_m", "must be > 0 in fragments mode, or fragments would break without end");
  c->no_crush_end_zone = t.non_negative("no_crush_end_zone_m", t.number("no_crush_end_zone_m", 0.0));
  t.reject_unknown();
  return c;
}

void CrushingSettings::check_sample(const SampleFacts& sample, const std::string& scene_path) const {
  auto fail = [&](const std::string& key, const std::string& what) {
    throw SceneError(scene_path + ": crushing." + key + ": " + what);
  };
  const double h = sample.height, r_max = sample.radius_max;
  if (2 * no_crush_end_zone >= h)
    fail("no_crush_end_zone_m", short_text(no_crush_end_zone) + " m at both platens covers the whole sample (height " +
         short_text(h) + " m), so no grain could break; it must be below half the height");
  if (comminution_radius > r_max)
    fail("comminution_radius_m", short_text(comminution_radius) + " m exceeds every grain's radius (largest " +
         short_text(r_max) + " m), so no grain could break");
  // A fragment is at most half its parent's radius and is itself crushed while above the
  // limit: a grain can become 8^g particles in g generations, g = log2(r_max / limit). The
  // fragments of an overloaded grain are overloaded at once, so a low limit is a cascade that
  // takes all memory within steps.
  if (mode == CrushMode::fragments && comminution_radius * kMaxFragmentGenerationsRatio < r_max)
    fail("comminution_radius_m", short_text(comminution_radius) + " m lets the largest grain (" + short_text(r_max) +
         " m) break through " + short_text(std::ceil(std::log2(r_max / comminution_radius))) +
         " generations of 8 fragments each; it must be at least 1/" + short_text(kMaxFragmentGenerationsRatio) +
         " of the largest radius");
}

}  // namespace dem
