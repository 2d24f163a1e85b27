// The subcommands of the live runtime: replay, live and latency; and devices, which lists the USB
// capture devices `live --usb` can open.
#pragma once

#include <CLI/CLI.hpp>

namespace mocapseg::cli {

void register_live_commands(CLI::App& app);

}  // namespace mocapseg::cli
