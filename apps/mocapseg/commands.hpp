// The subcommands of the mocapseg CLI.
#pragma once

#include <CLI/CLI.hpp>

namespace mocapseg::cli {

/// Adds every subcommand (segment, eval, ...) to `app`; each runs as its parse callback and
/// reports failure by throwing.
void register_commands(CLI::App& app);

}  // namespace mocapseg::cli
