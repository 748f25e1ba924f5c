// SPDX-License-Identifier: Apache-2.0
// Exit codes of edgetrackd and edgetrack, documented for systemd's RestartPreventExitStatus=.
#pragma once

namespace edgetrack {

inline constexpr int kExitOk = 0;
/// A runtime failure (source error, LCM unavailable): worth restarting.
inline constexpr int kExitRuntime = 1;
/// The command line is wrong.
inline constexpr int kExitUsage = 64;  // EX_USAGE
/// An input file is unusable (an image edgetrack pose cannot read).
inline constexpr int kExitDataError = 65;  // EX_DATAERR
/// An output file cannot be written (edgetrack pose --annotate's folder or pictures).
inline constexpr int kExitCantCreate = 73;  // EX_CANTCREAT
/// The configuration or calibration is invalid: restarting cannot help.
inline constexpr int kExitConfig = 78;  // EX_CONFIG

}  // namespace edgetrack
