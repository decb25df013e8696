// The effects a scene can name, one line each: the scene's [section] that switches an effect on
// and the function that parses it into the effect's settings (core/effect_settings.h). The
// scene loader walks this list; nothing else in the solver names an effect. The order is the
// order effects act in each stage of the step and are saved in a checkpoint: append new ones.
#pragma once
#include <memory>
#include <span>

#include "core/effect_settings.h"

namespace dem {

class TomlReader;

struct EffectType {
  const char* section;  // the scene's [section]
  std::shared_ptr<const EffectSettings> (*parse)(TomlReader& section);
};

std::span<const EffectType> effect_types();

}  // namespace dem
