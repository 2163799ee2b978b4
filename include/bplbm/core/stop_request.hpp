// Requests to stop a run early: the signals a scheduler or a user sends (SIGTERM, SIGINT, SIGUSR1), caught
// as a flag only (nothing else is safe in a handler). The time loop reads the flag at step boundaries, on
// every rank together (run::TimeLoop), and stops with a checkpoint and exit 5 (inputs/README.md, "Rules").
#pragma once

namespace bplbm::core {

/// Installs the handlers of SIGTERM, SIGINT and SIGUSR1 (after PETSc's, which they replace). Idempotent.
void install_stop_handlers();
/// The signal caught since install_stop_handlers() (the first one), or 0.
int stop_signal();
/// "SIGTERM", "SIGINT", "SIGUSR1" or "signal N".
const char* signal_name(int signal);

}  // namespace bplbm::core
