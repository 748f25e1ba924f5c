// SPDX-License-Identifier: Apache-2.0
// Renders and solves a preset's samples, in parallel worker processes with a timeout per sample.
#include "testbed/sweep_runner.h"

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "common/unique_fd.h"
#include "testbed/pose_bound.h"

namespace edgetrack::testbed {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// CPU time this thread has used, milliseconds.
double threadCpuMs() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

bool writeAll(int fd, const void* data, std::size_t size) {
  const auto* p = static_cast<const uint8_t*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

bool readAll(int fd, void* data, std::size_t size) {
  auto* p = static_cast<uint8_t*>(data);
  while (size > 0) {
    const ssize_t n = ::read(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// A pipe's read end in ends[0], its write end in ends[1]. False with errno set on failure.
bool openPipe(UniqueFd (&ends)[2]) {
  int fds[2];
  if (::pipe(fds) != 0) return false;
  ends[0].reset(fds[0]);
  ends[1].reset(fds[1]);
  return true;
}

struct Worker {
  pid_t pid = -1;
  UniqueFd request;   // parent writes sample indices
  UniqueFd response;  // parent reads SampleResults
  bool busy = false;
  uint32_t sample = 0;
  std::size_t lane = SIZE_MAX;  // index into the lane list; SIZE_MAX: none
  std::size_t lanePos = 0;      // next sample of the lane
  Clock::time_point deadline;
};

void closeWorker(Worker& w, bool kill) {
  w.request.reset();
  w.response.reset();
  if (w.pid > 0) {
    if (kill) ::kill(w.pid, SIGKILL);
    int status = 0;
    while (::waitpid(w.pid, &status, 0) < 0 && errno == EINTR) {
    }
  }
  w.pid = -1;
  w.busy = false;
}

[[noreturn]] void workerMain(const Preset& preset, const std::vector<Sample>& samples, int in,
                             int out) {
  cv::setNumThreads(1);  // one worker per core; OpenCV's own pool would oversubscribe
  std::string error;
  auto worker = SampleWorker::create(preset, &error);
  int32_t ready = worker ? 0 : -1;
  writeAll(out, &ready, sizeof ready);
  if (!worker) {
    const uint32_t length = static_cast<uint32_t>(error.size());
    writeAll(out, &length, sizeof length);
    writeAll(out, error.data(), length);
    ::_exit(1);
  }
  uint32_t index = 0;
  while (readAll(in, &index, sizeof index)) {
    SampleResult r;
    if (index < samples.size()) {
      r = worker->run(samples[index]);
    }
    r.index = index;
    if (!writeAll(out, &r, sizeof r)) break;
  }
  ::_exit(0);
}

bool spawn(Worker& w, const Preset& preset, const std::vector<Sample>& samples,
           const std::vector<Worker>& all, std::string* error) {
  UniqueFd toChild[2];
  UniqueFd fromChild[2];
  if (!openPipe(toChild) || !openPipe(fromChild)) {
    *error = fmt::format("pipe: {}", std::strerror(errno));
    return false;
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    *error = fmt::format("fork: {}", std::strerror(errno));
    return false;
  }
  if (pid == 0) {
    // The other workers' pipe ends must close here, or they would never see end-of-file. The
    // child leaves by _exit, so its copies of the owners never run their destructors.
    for (const Worker& o : all) {
      if (o.request.isValid()) ::close(o.request.get());
      if (o.response.isValid()) ::close(o.response.get());
    }
    toChild[1].reset();
    fromChild[0].reset();
    workerMain(preset, samples, toChild[0].get(), fromChild[1].get());
  }
  w.pid = pid;
  w.request = std::move(toChild[1]);
  w.response = std::move(fromChild[0]);
  w.busy = false;
  int32_t ready = -1;
  if (!readAll(w.response.get(), &ready, sizeof ready) || ready != 0) {
    uint32_t length = 0;
    std::array<char, 4096> message{};
    if (!readAll(w.response.get(), &length, sizeof length) || length >= message.size() ||
        !readAll(w.response.get(), message.data(), length)) {
      std::snprintf(message.data(), message.size(), "the worker process died while starting");
    }
    *error = fmt::format("cannot start a test-bed worker: {}", message.data());
    closeWorker(w, true);
    return false;
  }
  return true;
}

}  // namespace

const char* sampleStatusName(SampleStatus status) {
  switch (status) {
    case SampleStatus::kFound:
      return "found";
    case SampleStatus::kNotFound:
      return "not_found";
    case SampleStatus::kTimeout:
      return "timeout";
    case SampleStatus::kError:
      return "error";
  }
  return "?";
}

std::unique_ptr<SampleWorker> SampleWorker::create(const Preset& preset, std::string* error) {
  std::unique_ptr<SampleWorker> w(new SampleWorker());
  w->preset_ = preset;
  w->camera_ = presetCamera(preset);
  auto board = BoardSpec::parse(preset.boardText, error);
  if (!board) return nullptr;
  w->board_ = *board;
  w->renderer_ = Renderer::create(w->camera_, error);
  if (!w->renderer_) return nullptr;
  switch (preset.target) {
    case TargetType::kBoard: {
      CheckerboardOptions options;
      options.detector = preset.detector;
      options.fastCheck = preset.fastCheck;
      options.centredProfilesBelowPx = preset.centredProfilesBelowPx;
      w->tracker_ = CheckerboardTracker::create(1, w->board_, options, error);
      if (!w->tracker_) return nullptr;
      break;
    }
    case TargetType::kTag: {
      AprilTagOptions o = preset.apriltag;
      o.family = preset.tag.family;
      auto detector = AprilTagDetector::create(o, error);
      if (!detector) return nullptr;
      w->tracker_ = makeAprilTagTracker(1, detector, preset.tag.tagId, preset.tag.sizeM, error);
      if (!w->tracker_) return nullptr;
      break;
    }
    case TargetType::kCube: {
      AprilTagOptions o = preset.apriltag;
      o.family = preset.cube.family;
      auto detector = AprilTagDetector::create(o, error);
      if (!detector) return nullptr;
      w->cubeLayout_ = presetCubeLayout(preset);
      w->tracker_ = makeTagBundleTracker(1, detector, w->cubeLayout_, error);
      if (!w->tracker_) return nullptr;
      break;
    }
    case TargetType::kNone:
      for (TagFamily family : preset.falseFamilies) {
        AprilTagOptions o = preset.apriltag;
        o.family = family;
        FalseFamily f;
        f.detector = AprilTagDetector::create(o, error);
        if (!f.detector) return nullptr;
        // Every id configured: any detection that gets a pose is one the daemon would publish.
        for (int id = 0; id < tagFamilyIdCount(family); ++id) {
          auto t = makeAprilTagTracker(static_cast<uint16_t>(id + 1), f.detector, id, 0.05, error);
          if (!t) return nullptr;
          f.trackers.push_back(std::move(t));
        }
        w->falseFamilies_.push_back(std::move(f));
      }
      if (!preset.falseBoardText.empty()) {
        w->falseBoard_ = CheckerboardTracker::create(
            1, *BoardSpec::parse(preset.falseBoardText, nullptr), CheckerboardOptions{}, error);
        if (!w->falseBoard_) return nullptr;
      }
      break;
  }
  w->image_.assign(static_cast<std::size_t>(w->camera_.width) * w->camera_.height, 0);
  Scene& s = w->scene_;
  s.count = 1;
  s.targets[0].id = 1;
  s.targets[0].board.squaresX = w->board_.innerCornersX + 1;
  s.targets[0].board.squaresY = w->board_.innerCornersY + 1;
  s.targets[0].board.squareSizeM = w->board_.squareSizeM;
  s.targets[0].board.marginM = w->board_.squareSizeM;
  if (preset.target == TargetType::kTag) {
    s.targets[0].kind = PatternKind::kAprilTag;
    s.targets[0].tag = presetTagPattern(preset);
  }
  const Realism& r = preset.realism;
  s.light.directionCam = r.lightDirection;
  s.light.ambient = r.ambient;
  s.light.diffuse = r.diffuse;
  s.settings.supersamples = r.supersamples;
  return w;
}

int SampleWorker::render(const Sample& sample) {
  const Realism& r = preset_.realism;
  SensorEffects effects = r.sensor;
  effects.motionBlurAngleDeg = sample.motionBlurAngleDeg;
  std::string background = r.background;
  if (preset_.target == TargetType::kNone) {
    scene_.count = 0;
    const SweepBlock* block = nullptr;
    // The block of this sample: kEmpty samples carry their scene in `value` (0, 1, 2).
    background = sample.value == 2 ? "clutter" : "flat";
    for (const SweepBlock& b : preset_.blocks) {
      if ((b.scene == "noise") == (sample.value == 1)) block = &b;
    }
    if (sample.value == 1 && block != nullptr) {
      effects.readNoiseSigma = std::max(effects.readNoiseSigma, block->noiseSigma);
    }
  } else if (preset_.target == TargetType::kCube) {
    scene_.count = 0;
    const int rc = appendTaggedObject(scene_, 1, cubeLayout_, sample.truth);
    if (rc != 0) return rc;
  } else {
    scene_.targets[0].pose = sample.truth;
  }
  if (background == "sky") {
    scene_.background = Background::sky();
  } else if (background == "clutter") {
    scene_.background = Background::clutter(sample.clutterSeed);
  } else if (preset_.target == TargetType::kNone) {
    const auto g = static_cast<float>(sample.greyLevel);
    scene_.background = Background::flat(g, g, g);
  } else {
    scene_.background = Background::flat(0.5f, 0.5f, 0.5f);
  }
  const auto t0 = Clock::now();
  const int rc = renderer_->render(scene_, PixelFormat::kGray8, image_.data(), camera_.width);
  lastRenderMs_ = msSince(t0);
  if (rc != 0) return rc;
  if (preset_.target == TargetType::kBoard) {
    const std::size_t n = static_cast<std::size_t>(camera_.width) * camera_.height;
    expected_.resize(n);
    variance_.resize(n);
    const int rc1 = sensor_.expected(effects, image_.data(), camera_.width, camera_.height,
                                     camera_.width, expected_.data(), variance_.data());
    if (rc1 != 0) return rc1;
  }
  const auto t1 = Clock::now();
  const int rc2 = sensor_.apply(effects, sample.seed, image_.data(), camera_.width, camera_.height,
                                camera_.width);
  lastEffectsMs_ = msSince(t1);
  return rc2;
}

SampleResult SampleWorker::run(const Sample& sample) {
  SampleResult r;
  r.index = sample.index;
  if (render(sample) != 0) {
    r.status = SampleStatus::kError;
    return r;
  }
  r.renderMs = lastRenderMs_;
  r.effectsMs = lastEffectsMs_;
  if (preset_.target == TargetType::kBoard) {
    const PoseBound bound = boardPoseBound(expected_.data(), variance_.data(), camera_,
                                           scene_.targets[0].board, sample.truth);
    r.boundValid = bound.valid;
    for (int i = 0; i < 9; ++i) r.positionBound[i] = bound.covariance(i / 3, i % 3);
  }
  const cv::Mat gray(camera_.height, camera_.width, CV_8UC1, image_.data());
  ++frameSeq_;
  if (preset_.target == TargetType::kNone) {
    const auto t0 = Clock::now();
    const double cpu0 = threadCpuMs();
    for (std::size_t k = 0; k < falseFamilies_.size() && k < 4; ++k) {
      FalseFamily& f = falseFamilies_[k];
      const uint64_t before = f.detector->counters().detections;
      TargetObservation obs;
      for (auto& t : f.trackers) {
        t->reset();  // every empty frame is a fresh look: no tracking carried over
        t->beginFrame(frameSeq_);
      }
      for (auto& t : f.trackers) {
        t->process(gray, camera_, obs);
        if (obs.found) ++r.falsePosed[k];
      }
      r.falseRaw[k] = static_cast<uint32_t>(f.detector->counters().detections - before);
    }
    if (falseBoard_) {
      TargetObservation obs;
      falseBoard_->reset();  // a fresh full search on every frame
      falseBoard_->process(gray, camera_, obs);
      r.falseBoards = obs.found ? 1 : 0;
    }
    r.solveMs = msSince(t0);
    r.solveCpuMs = threadCpuMs() - cpu0;
    r.status =
        r.falsePosed[0] > 0 || r.falseBoards > 0 ? SampleStatus::kFound : SampleStatus::kNotFound;
    return r;
  }
  TargetObservation obs;
  // A fresh sighting unless this sample continues a sequence through the same tracker.
  if (!preset_.sequence || sample.laneStart) tracker_->reset();
  tracker_->beginFrame(frameSeq_);
  const auto t0 = Clock::now();
  const double cpu0 = threadCpuMs();
  tracker_->process(gray, camera_, obs);
  r.solveMs = msSince(t0);
  r.solveCpuMs = threadCpuMs() - cpu0;
  r.flags = obs.flags;
  r.corners = obs.cornerCount;
  r.reprojectionPx = obs.reprojectionErrorPx;
  r.ambiguity = obs.ambiguity;
  r.tagCount = obs.tagCount;
  r.status = obs.found ? SampleStatus::kFound : SampleStatus::kNotFound;
  if (obs.found) {
    const Eigen::Quaterniond q = obs.pose.orientation.normalized();
    for (int i = 0; i < 3; ++i) r.positionM[i] = obs.pose.positionM[i];
    r.orientationWxyz[0] = q.w();
    r.orientationWxyz[1] = q.x();
    r.orientationWxyz[2] = q.y();
    r.orientationWxyz[3] = q.z();
    r.covarianceValid = obs.covarianceValid;
    std::copy(obs.covariance.begin(), obs.covariance.end(), r.covariance);
  }
  return r;
}

int runSweep(const Preset& preset, const std::vector<Sample>& samples, const RunOptions& options,
             std::vector<SampleResult>& results, std::string* error) {
  results.assign(samples.size(), SampleResult{});
  for (std::size_t i = 0; i < samples.size(); ++i) results[i].index = static_cast<uint32_t>(i);
  if (samples.empty()) return 0;
  // A worker killed mid-write must not kill us with SIGPIPE.
  ::signal(SIGPIPE, SIG_IGN);
  const int jobs =
      std::clamp<int>(options.jobs, 1, static_cast<int>(std::min<std::size_t>(64, samples.size())));
  std::vector<Worker> workers(static_cast<std::size_t>(jobs));
  std::string e;
  for (Worker& w : workers) {
    if (!spawn(w, preset, samples, workers, &e)) {
      for (Worker& o : workers) closeWorker(o, true);
      if (error != nullptr) *error = e;
      return -1;
    }
  }
  const auto timeout = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(preset.solveTimeoutS));
  // Lanes: runs of samples sharing Sample::lane, each handed whole to one worker, in order.
  std::vector<std::vector<uint32_t>> lanes;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (i == 0 || samples[i].lane != samples[i - 1].lane) lanes.emplace_back();
    lanes.back().push_back(static_cast<uint32_t>(i));
  }
  std::size_t nextLane = 0;
  std::size_t done = 0;
  const auto finish = [&](Worker& w) {
    w.busy = false;
    ++done;
    if (options.progress) options.progress(done, samples.size());
  };
  const auto restart = [&](Worker& w, SampleStatus status) {
    results[w.sample].status = status;
    closeWorker(w, true);
    finish(w);
    if (!spawn(w, preset, samples, workers, &e)) {
      if (error != nullptr) *error = e;
      return false;
    }
    return true;
  };
  while (done < samples.size()) {
    for (Worker& w : workers) {
      if (!w.busy && w.pid > 0 && (w.lane == SIZE_MAX || w.lanePos >= lanes[w.lane].size())) {
        w.lane = SIZE_MAX;
        if (nextLane < lanes.size()) {
          w.lane = nextLane++;
          w.lanePos = 0;
        }
      }
      if (!w.busy && w.pid > 0 && w.lane != SIZE_MAX) {
        const uint32_t index = lanes[w.lane][w.lanePos++];
        w.sample = index;
        w.busy = true;
        w.deadline = Clock::now() + timeout;
        if (!writeAll(w.request.get(), &index, sizeof index)) {
          if (!restart(w, SampleStatus::kError)) return -1;
        }
      }
    }
    std::vector<pollfd> fds;
    std::vector<Worker*> owners;
    auto wait = timeout;
    const auto now = Clock::now();
    for (Worker& w : workers) {
      if (!w.busy) continue;
      fds.push_back({w.response.get(), POLLIN, 0});
      owners.push_back(&w);
      wait = std::min(wait, std::max(Clock::duration::zero(), w.deadline - now));
    }
    if (fds.empty()) break;
    const int ms =
        static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(wait).count()) + 1;
    const int n = ::poll(fds.data(), fds.size(), ms);
    if (n < 0 && errno != EINTR) {
      if (error != nullptr) *error = fmt::format("poll: {}", std::strerror(errno));
      for (Worker& o : workers) closeWorker(o, true);
      return -1;
    }
    for (std::size_t k = 0; k < fds.size(); ++k) {
      Worker& w = *owners[k];
      if ((fds[k].revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
        SampleResult r;
        if (readAll(w.response.get(), &r, sizeof r) && r.index == w.sample) {
          results[w.sample] = r;
          finish(w);
        } else if (!restart(w, SampleStatus::kError)) {
          return -1;
        }
      } else if (Clock::now() >= w.deadline) {
        if (!restart(w, SampleStatus::kTimeout)) return -1;
      }
    }
  }
  for (Worker& w : workers) closeWorker(w, false);
  return 0;
}

}  // namespace edgetrack::testbed
