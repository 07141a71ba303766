#pragma once
// The learning options shared by ftd-train and ftd-eval: declared once on a cli::Parser, read
// once into ClipOptions and TrainerOptions, so both tools accept the same flags.

#include "core/ftd/trainer.hpp"
#include "common/cli/cli.hpp"
#include "tools/common/performer_clip.hpp"

namespace ftd::tools {

void declareLearningOptions(cli::Parser &args);

// Throws std::runtime_error naming the option on a bad value.
ClipOptions clipOptions(const cli::Parser &args);
texture::TrainerOptions trainerOptions(const cli::Parser &args);

}  // namespace ftd::tools
