// SIGINT and SIGTERM as a stop request. The handler only records the signal (all a handler may safely do);
// the process polls StopSignal() and shuts down in its own time, leaving its files complete.
#pragma once

namespace rqf {

// Installs the handlers for SIGINT and SIGTERM (once per process).
void InstallStopSignalHandlers();

// The signal received (SIGINT or SIGTERM), or 0 if none.
int StopSignal();

}  // namespace rqf
