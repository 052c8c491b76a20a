#pragma once
/// Process-wide stop request set by SIGINT / SIGTERM (or by code) and polled by the loops.
/// The one piece of global state in bldc::rt, because a signal handler can reach nothing else.

namespace bldc::rt {

/// Start-up, main thread, before other threads start. Installs handlers for SIGINT and SIGTERM
/// that only set the stop flag (async-signal-safe: one lock-free atomic store). The handlers are
/// one-shot (SA_RESETHAND): a second Ctrl-C kills a process whose shutdown hangs. SA_RESTART is
/// set, so blocking calls are not interrupted: loops must poll StopRequested() with a bounded
/// wait. Returns false if sigaction refused (errno is left set).
bool InstallStopSignalHandlers() noexcept;

/// Any thread (and signal handlers): true once a stop was requested. Wait-free.
bool StopRequested() noexcept;

/// Any thread (and signal handlers): requests a stop. Wait-free, async-signal-safe.
void RequestStop() noexcept;

/// Clears the request (tests, or a server that restarts its loops). Any thread.
void ClearStopRequest() noexcept;

}  // namespace bldc::rt
