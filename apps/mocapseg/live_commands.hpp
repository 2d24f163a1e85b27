// The subcommands that run the live runtime: replay and latency.
#pragma once

#include <CLI/CLI.hpp>

namespace mocapseg::cli {

void register_live_commands(CLI::App& app);

}  // namespace mocapseg::cli
