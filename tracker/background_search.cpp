// SPDX-License-Identifier: Apache-2.0
// A full search run beside the frame path: the CPU clock, the worker's priority, the budget.
#include "tracker/background_search.h"

#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

namespace edgetrack {

int64_t threadCpuUs() {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0;
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

void lowerThreadPriority() {
  // Both calls act on the calling thread only (pid 0, its tid): the frame loop keeps its policy.
  // Ten nice levels below the thread that made it (its own nice is inherited), so a daemon run at
  // a raised priority keeps the same order.
  const auto tid = static_cast<id_t>(syscall(SYS_gettid));
  errno = 0;
  const int nice = getpriority(PRIO_PROCESS, tid);
  sched_param param{};
  (void)sched_setscheduler(0, SCHED_BATCH, &param);
  if (errno == 0) (void)setpriority(PRIO_PROCESS, tid, std::min(nice + 10, 19));
}

CpuBudget::CpuBudget(double share) : share_(share > 0 ? std::min(share, 1.0) : 0) {
  capacityUs_ = share_ * static_cast<double>(kCapacityWindowUs);
  tokensUs_ = capacityUs_;
}

void CpuBudget::refill(int64_t nowUs) {
  if (!started_) {
    started_ = true;
    lastUs_ = nowUs;
    return;
  }
  if (nowUs > lastUs_) {
    tokensUs_ = std::min(capacityUs_, tokensUs_ + share_ * static_cast<double>(nowUs - lastUs_));
    lastUs_ = nowUs;
  }
}

bool CpuBudget::allows(int64_t nowUs) {
  if (!limited()) return true;
  refill(nowUs);
  // A search dearer than the whole bucket waits for a full one, else it would never run.
  const double need = std::min(lastCostUs_, capacityUs_);
  return tokensUs_ > 0 && tokensUs_ >= need;
}

void CpuBudget::charge(int64_t nowUs, int64_t cpuUs) {
  if (!limited()) return;
  refill(nowUs);
  const double cost = static_cast<double>(std::max<int64_t>(cpuUs, 0));
  tokensUs_ -= cost;
  lastCostUs_ = cost;
}

}  // namespace edgetrack
