#include "client/interrupt.h"

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <thread>

namespace armbench::client {
namespace {

std::atomic<bool> interrupted{false};
std::mutex mutex;
grpc::ClientContext* in_flight = nullptr;  // guarded by mutex
int pollers = 0;                           // live InterruptPolls; guarded by mutex

sigset_t InterruptSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  return set;
}

}  // namespace

void InstallInterruptWatcher() {
  static std::once_flag once;
  std::call_once(once, [] {
    sigset_t set = InterruptSignals();
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::thread([set] {
      for (;;) {
        int signal = 0;
        if (sigwait(&set, &signal) != 0) continue;
        const bool again = interrupted.exchange(true);
        std::lock_guard<std::mutex> lock(mutex);
        // A second Ctrl-C, or one that nothing cancels or polls for, ends the process at once.
        if (again || (in_flight == nullptr && pollers == 0)) std::_Exit(kExitInterrupted);
        if (in_flight != nullptr) in_flight->TryCancel();
      }
    }).detach();
  });
}

bool Interrupted() { return interrupted.load(); }

InterruptPoll::InterruptPoll() {
  std::lock_guard<std::mutex> lock(mutex);
  ++pollers;
}

InterruptPoll::~InterruptPoll() {
  std::lock_guard<std::mutex> lock(mutex);
  --pollers;
}

const std::atomic<bool>* InterruptPoll::flag() const { return &interrupted; }

CancelOnInterrupt::CancelOnInterrupt(grpc::ClientContext* context) {
  std::lock_guard<std::mutex> lock(mutex);
  previous_ = in_flight;
  in_flight = context;
  if (interrupted.load()) context->TryCancel();
}

CancelOnInterrupt::~CancelOnInterrupt() {
  std::lock_guard<std::mutex> lock(mutex);
  in_flight = previous_;
}

}  // namespace armbench::client
