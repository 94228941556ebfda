#pragma once
// Ctrl-C (SIGINT) while a run streams: the stream in flight is cancelled and the command writes
// what it has, with a summary marked cancelled (exit status kExitInterrupted). SIGINT is taken by
// a watcher thread with sigwait, not by a signal handler, so that it may call into gRPC.

#include <grpcpp/client_context.h>

#include <atomic>

#include "client/exit_code.h"  // kExitInterrupted

namespace armbench::client {

/// Blocks SIGINT in the calling thread (and so in every thread started after it) and starts the
/// watcher. Call first in main(), before any thread is started. On SIGINT the watcher cancels
/// the stream in flight, if any; with none, the process exits with kExitInterrupted.
void InstallInterruptWatcher();

/// True once SIGINT has been received.
bool Interrupted();

/// While alive, SIGINT sets flag() instead of ending the process when no stream is in flight,
/// for a command that polls it between its own calls (a study).
class InterruptPoll {
 public:
  InterruptPoll();
  ~InterruptPoll();
  InterruptPoll(const InterruptPoll&) = delete;
  InterruptPoll& operator=(const InterruptPoll&) = delete;
  const std::atomic<bool>* flag() const;
};

/// While alive, SIGINT cancels `context` (one at a time: the latest registered).
class CancelOnInterrupt {
 public:
  explicit CancelOnInterrupt(grpc::ClientContext* context);
  ~CancelOnInterrupt();
  CancelOnInterrupt(const CancelOnInterrupt&) = delete;
  CancelOnInterrupt& operator=(const CancelOnInterrupt&) = delete;

 private:
  grpc::ClientContext* previous_;
};

}  // namespace armbench::client
