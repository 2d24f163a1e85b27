// mocapseg compare: several segmenters on the same takes, scored the same way, in one table.
// mocapseg stability: how each change detector's boundaries settle as a take goes on.
#pragma once

#include <CLI/CLI.hpp>

namespace mocapseg::cli {

void register_compare_command(CLI::App& app);

}  // namespace mocapseg::cli
