#include "sceneflow/train/distributed.hpp"

#include <ATen/ATen.h>
#include <c10/util/Exception.h>
#include <fmt/core.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <thread>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "sceneflow/core/error.hpp"

#ifdef USE_C10D_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

extern char** environ;

namespace sceneflow::train {

namespace {

using Clock = std::chrono::steady_clock;

std::string first_line(const std::string& text) {
  const auto end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

// The message of a c10d failure without LibTorch's backtrace.
std::string describe(const std::exception& e) {
  if (const auto* c10 = dynamic_cast<const c10::Error*>(&e)) return first_line(c10->what_without_backtrace());
  return first_line(e.what());
}

int parse_int(const std::string& name, const std::string& text, int min, int max) {
  std::size_t used = 0;
  long value = 0;
  try {
    value = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || value < min || value > max) {
    throw core::ConfigError(name, fmt::format("must be an integer in [{}, {}], got '{}'", min, max, text));
  }
  return static_cast<int>(value);
}

const char* env(const char* name) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0' ? value : nullptr;
}

bool is_loopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

}  // namespace

DistributedOptions distributed_options_from_environment(const std::string& rendezvous) {
  DistributedOptions o;
  const char* world = env("WORLD_SIZE");
  if (world == nullptr) {
    if (!rendezvous.empty()) {
      throw core::ConfigError("rendezvous", "needs WORLD_SIZE and RANK in the environment of every process");
    }
    if (env("RANK") != nullptr) throw core::ConfigError("WORLD_SIZE", "is not set although RANK is");
    return o;
  }
  o.world_size = parse_int("WORLD_SIZE", world, 1, 1 << 16);
  const char* rank = env("RANK");
  if (rank == nullptr) throw core::ConfigError("RANK", "is not set although WORLD_SIZE is");
  o.rank = parse_int("RANK", rank, 0, o.world_size - 1);
  if (const char* addr = env("MASTER_ADDR")) o.master_addr = addr;
  if (const char* port = env("MASTER_PORT")) o.master_port = parse_int("MASTER_PORT", port, 1, 65535);
  if (!rendezvous.empty()) {
    const auto colon = rendezvous.rfind(':');
    if (colon == std::string::npos || colon == 0) {
      throw core::ConfigError("rendezvous", fmt::format("must be HOST:PORT, got '{}'", rendezvous));
    }
    o.master_addr = rendezvous.substr(0, colon);
    o.master_port = parse_int("rendezvous", rendezvous.substr(colon + 1), 1, 65535);
  }
  const char* launcher = env("SCENEFLOW_LAUNCHER_STORE");
  o.rank0_hosts_store = launcher == nullptr || std::string(launcher) != "1";
  return o;
}

// ---------------------------------------------------------------------------------------------------------------
// Communicator

struct Communicator::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> gloo;
#ifdef USE_C10D_NCCL
  c10::intrusive_ptr<c10d::ProcessGroupNCCL> nccl;
#endif
  c10::Device device = c10::Device(c10::kCPU);

  c10::intrusive_ptr<c10d::Work> allreduce(std::vector<at::Tensor>& tensors) {
#ifdef USE_C10D_NCCL
    if (nccl) return nccl->allreduce(tensors);
#endif
    return gloo->allreduce(tensors);
  }
  c10::intrusive_ptr<c10d::Work> broadcast(std::vector<at::Tensor>& tensors, int root) {
    c10d::BroadcastOptions options;
    options.rootRank = root;
#ifdef USE_C10D_NCCL
    if (nccl) return nccl->broadcast(tensors, options);
#endif
    return gloo->broadcast(tensors, options);
  }
};

struct Communicator::Pending::Work {
  c10::intrusive_ptr<c10d::Work> work;
  at::Tensor tensor;  // kept alive until the collective is done
  std::string what;
};

std::shared_ptr<Communicator> Communicator::connect(const DistributedOptions& o) {
  if (o.world_size < 1 || o.rank < 0 || o.rank >= o.world_size) {
    throw core::ConfigError("RANK", fmt::format("rank {} is outside a world of {}", o.rank, o.world_size));
  }
  auto impl = std::make_unique<Impl>();
  const std::string where = fmt::format("{}:{}", o.master_addr, o.master_port);
  try {
    c10d::TCPStoreOptions store_options;
    store_options.port = static_cast<std::uint16_t>(o.master_port);
    store_options.isServer = o.rank == 0 && o.rank0_hosts_store;
    store_options.waitWorkers = false;
    store_options.timeout = o.timeout;
    auto tcp = c10::make_intrusive<c10d::TCPStore>(o.master_addr, store_options);
    impl->store = c10::make_intrusive<c10d::PrefixStore>("sceneflow", tcp);
    if (o.backend == "gloo") {
      auto options = c10d::ProcessGroupGloo::Options::create(o.timeout);
      if (const char* iface = env("GLOO_SOCKET_IFNAME")) {
        options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(iface));
      } else if (is_loopback(o.master_addr)) {
        options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
      } else {
        options->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
      }
      options->threads = 2;
      impl->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(impl->store, o.rank, o.world_size, options);
    } else if (o.backend == "nccl") {
#ifdef USE_C10D_NCCL
      auto options = c10d::ProcessGroupNCCL::Options::create();
      options->timeout = o.timeout;
      impl->nccl = c10::make_intrusive<c10d::ProcessGroupNCCL>(impl->store, o.rank, o.world_size, options);
      impl->device = c10::Device(c10::kCUDA, 0);
#else
      throw core::ConfigError("backend", "nccl needs a build against a CUDA LibTorch with NCCL; this one has gloo");
#endif
    } else {
      throw core::ConfigError("backend", fmt::format("must be gloo or nccl, got '{}'", o.backend));
    }
  } catch (const core::Error&) {
    throw;
  } catch (const std::exception& e) {
    throw core::Error(
        fmt::format("rank {} of {}: cannot join the run at {}: {}", o.rank, o.world_size, where, describe(e)));
  }
  return std::shared_ptr<Communicator>(new Communicator(std::move(impl), o.rank, o.world_size));
}

Communicator::Communicator(std::unique_ptr<Impl> impl, int rank, int size)
    : impl_(std::move(impl)), rank_(rank), size_(size) {}

Communicator::~Communicator() = default;

Communicator::Pending::Pending(Communicator& owner, std::unique_ptr<Work> work, std::int64_t bytes)
    : owner_(owner), work_(std::move(work)), bytes_(bytes) {}

Communicator::Pending::~Pending() {
  if (done_ || work_->work->isCompleted()) return;
  // Abandoned while running: only on the way out of a failed step (an exception unwinding the trainer). Waiting
  // here could take the whole timeout, once per bucket; freeing the tensor could let the collective write into
  // freed memory. So it is kept, with its tensor, until the process ends.
  static std::mutex mutex;
  static auto* abandoned = new std::vector<std::unique_ptr<Work>>();
  const std::lock_guard<std::mutex> lock(mutex);
  abandoned->push_back(std::move(work_));
}

void Communicator::Pending::wait() {
  if (done_) return;
  owner_.wait(*this);
}

void Communicator::wait(Pending& pending) {
  const auto started = Clock::now();
  pending.done_ = true;
  try {
    pending.work_->work->wait();
  } catch (const std::exception& e) {
    throw core::Error(fmt::format("rank {} of {}: {} failed (another rank stopped, or the timeout passed): {}", rank_,
                                  size_, pending.work_->what, describe(e)));
  }
  stats_.wait_seconds += std::chrono::duration<double>(Clock::now() - started).count();
}

std::unique_ptr<Communicator::Pending> Communicator::start_sum(at::Tensor& tensor, const char* what) {
  TORCH_CHECK(tensor.is_contiguous(), "Communicator::start_sum: the tensor must be contiguous");
  auto work = std::make_unique<Pending::Work>();
  work->tensor = tensor;
  work->what = what;
  std::vector<at::Tensor> tensors{tensor};
  try {
    work->work = impl_->allreduce(tensors);
  } catch (const std::exception& e) {
    throw core::Error(fmt::format("rank {} of {}: {} failed: {}", rank_, size_, work->what, describe(e)));
  }
  const std::int64_t bytes = tensor.numel() * static_cast<std::int64_t>(tensor.element_size());
  ++stats_.all_reduces;
  stats_.bytes += bytes;
  return std::unique_ptr<Pending>(new Pending(*this, std::move(work), bytes));
}

void Communicator::sum(at::Tensor& tensor) {
  const bool on_device = tensor.device() == impl_->device;
  at::Tensor buffer = on_device ? tensor : tensor.to(impl_->device);
  start_sum(buffer)->wait();
  if (!on_device) tensor.copy_(buffer);
}

void Communicator::sum(std::vector<double>& values) {
  if (values.empty()) return;
  at::Tensor t = at::from_blob(values.data(), {static_cast<std::int64_t>(values.size())}, at::kDouble);
  sum(t);
}

void Communicator::broadcast(std::vector<double>& values, int root) {
  at::Tensor host = at::from_blob(values.data(), {static_cast<std::int64_t>(values.size())}, at::kDouble);
  at::Tensor t = host.device() == impl_->device ? host : host.to(impl_->device);
  std::vector<at::Tensor> tensors{t};
  const auto started = Clock::now();
  try {
    impl_->broadcast(tensors, root)->wait();
  } catch (const std::exception& e) {
    throw core::Error(fmt::format("rank {} of {}: broadcast failed: {}", rank_, size_, describe(e)));
  }
  if (!t.is_same(host)) host.copy_(t);
  stats_.wait_seconds += std::chrono::duration<double>(Clock::now() - started).count();
}

// ---------------------------------------------------------------------------------------------------------------
// GradientReducer

GradientReducer::GradientReducer(std::shared_ptr<Communicator> communicator, std::vector<at::Tensor> parameters,
                                 std::int64_t bucket_bytes)
    : communicator_(std::move(communicator)), parameters_(std::move(parameters)) {
  const std::size_t n = parameters_.size();
  bucket_of_.assign(n, 0);
  offset_.assign(n, 0);
  arrived_.assign(n, false);
  // Reverse registration order: the output layers' gradients come first in the backward pass.
  std::vector<std::vector<std::size_t>> groups;
  std::int64_t filled = 0;
  for (std::size_t k = n; k-- > 0;) {
    const at::Tensor& p = parameters_[k];
    if (!p.requires_grad()) continue;
    const std::int64_t bytes = p.numel() * static_cast<std::int64_t>(p.element_size());
    if (groups.empty() || (filled > 0 && filled + bytes > bucket_bytes)) {
      groups.emplace_back();
      filled = 0;
    }
    groups.back().push_back(k);
    filled += bytes;
  }
  buckets_.resize(groups.size());
  for (std::size_t b = 0; b < groups.size(); ++b) {
    std::int64_t numel = 0;
    for (const std::size_t k : groups[b]) {
      bucket_of_[k] = b;
      offset_[k] = numel;
      numel += parameters_[k].numel();
    }
    const at::Tensor& first = parameters_[groups[b].front()];
    buckets_[b].flat = at::zeros({numel}, first.options().requires_grad(false));
    buckets_[b].params = groups[b];
    bytes_per_step_ += numel * static_cast<std::int64_t>(first.element_size());
  }
  for (std::size_t b = 0; b < buckets_.size(); ++b) {
    for (const std::size_t k : buckets_[b].params) {
      hooks_.push_back(parameters_[k].register_hook([this, k](const at::Tensor& grad) { on_gradient(k, grad); }));
    }
  }
}

GradientReducer::~GradientReducer() {
  std::size_t h = 0;
  for (const auto& bucket : buckets_) {
    for (const std::size_t k : bucket.params) parameters_[k].remove_hook(hooks_[h++]);
  }
}

void GradientReducer::on_gradient(std::size_t param, const at::Tensor& grad) {
  Bucket& bucket = buckets_[bucket_of_[param]];
  at::NoGradGuard no_grad;
  at::Tensor slice = bucket.flat.narrow(0, offset_[param], parameters_[param].numel());
  if (arrived_[param]) {
    slice.add_(grad.reshape({-1}));  // a second gradient for the same parameter (backward called twice)
    return;
  }
  slice.copy_(grad.reshape({-1}));
  arrived_[param] = true;
  ++bucket.arrived;
  start_ready_buckets();
}

void GradientReducer::start_ready_buckets() {
  while (next_bucket_ < buckets_.size() &&
         buckets_[next_bucket_].arrived == static_cast<std::int64_t>(buckets_[next_bucket_].params.size())) {
    Bucket& bucket = buckets_[next_bucket_++];
    bucket.pending = communicator_->start_sum(bucket.flat, "gradient all-reduce");
  }
}

void GradientReducer::finish() {
  at::NoGradGuard no_grad;
  for (std::size_t b = next_bucket_; b < buckets_.size(); ++b) {
    Bucket& bucket = buckets_[b];
    for (const std::size_t k : bucket.params) {
      if (!arrived_[k]) {
        bucket.flat.narrow(0, offset_[k], parameters_[k].numel()).zero_();
        arrived_[k] = true;
        ++bucket.arrived;
      }
    }
  }
  start_ready_buckets();
  for (Bucket& bucket : buckets_) {
    bucket.pending->wait();
    bucket.pending.reset();
    for (const std::size_t k : bucket.params) {
      at::Tensor& p = parameters_[k];
      const at::Tensor sum = bucket.flat.narrow(0, offset_[k], p.numel()).view(p.sizes());
      if (p.grad().defined()) {
        p.mutable_grad().copy_(sum);
      } else {
        p.mutable_grad() = sum.clone();
      }
      arrived_[k] = false;
    }
    bucket.arrived = 0;
  }
  next_bucket_ = 0;
}

// ---------------------------------------------------------------------------------------------------------------
// LocalRendezvous, run_local_ranks

struct LocalRendezvous::Impl {
  c10::intrusive_ptr<c10d::TCPStore> store;
};

LocalRendezvous::LocalRendezvous(std::chrono::milliseconds timeout) : impl_(std::make_unique<Impl>()) {
  try {
    c10d::TCPStoreOptions options;
    options.port = 0;  // the system picks a free port
    options.isServer = true;
    options.waitWorkers = false;
    options.timeout = timeout;
    impl_->store = c10::make_intrusive<c10d::TCPStore>("127.0.0.1", options);
  } catch (const std::exception& e) {
    throw core::Error("cannot start the rendezvous store on 127.0.0.1: " + describe(e));
  }
}

LocalRendezvous::~LocalRendezvous() = default;

int LocalRendezvous::port() const { return impl_->store->getPort(); }

namespace {

volatile sig_atomic_t forwarded_signal = 0;

void remember_signal(int signal) { forwarded_signal = signal; }

std::string how_it_ended(int status) {
  if (WIFEXITED(status)) return fmt::format("exited with code {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int s = WTERMSIG(status);
    const char* name = strsignal(s);
    return fmt::format("was killed by signal {} ({})", s, name != nullptr ? name : "?");
  }
  return "ended";
}

bool failed(int status) { return !(WIFEXITED(status) && WEXITSTATUS(status) == 0); }

// The environment of rank `rank`: this process's, with the rendezvous variables replaced.
std::vector<std::string> rank_environment(int rank, int nproc, std::uint16_t port) {
  const std::map<std::string, std::string> set = {
      {"RANK", std::to_string(rank)},        {"LOCAL_RANK", std::to_string(rank)},
      {"WORLD_SIZE", std::to_string(nproc)}, {"LOCAL_WORLD_SIZE", std::to_string(nproc)},
      {"MASTER_ADDR", "127.0.0.1"},          {"MASTER_PORT", std::to_string(port)},
      {"SCENEFLOW_LAUNCHER_STORE", "1"}};
  std::vector<std::string> out;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    const std::string name = entry.substr(0, entry.find('='));
    if (set.count(name) == 0) out.push_back(entry);
  }
  for (const auto& [name, value] : set) out.push_back(name + "=" + value);
  return out;
}

}  // namespace

int run_local_ranks(int nproc, const std::string& program, const std::vector<std::string>& arguments,
                    std::chrono::milliseconds timeout, std::chrono::seconds grace) {
  if (nproc < 1) throw core::ConfigError("nproc", fmt::format("must be >= 1, got {}", nproc));
  const LocalRendezvous store(timeout);  // lives in this process for the whole run
  const auto port = static_cast<std::uint16_t>(store.port());

  struct sigaction action {};
  action.sa_handler = remember_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: waitpid returns with EINTR
  struct sigaction old_int {
  }, old_term{};
  sigaction(SIGINT, &action, &old_int);
  sigaction(SIGTERM, &action, &old_term);
  forwarded_signal = 0;

  std::vector<pid_t> pids;
  std::map<pid_t, int> rank_of;
  const auto stop_all = [&](int signal) {
    for (const pid_t pid : pids) {
      if (rank_of.count(pid) > 0) ::kill(pid, signal);
    }
  };
  for (int rank = 0; rank < nproc; ++rank) {
    std::vector<std::string> args{program};
    args.insert(args.end(), arguments.begin(), arguments.end());
    const std::vector<std::string> environment = rank_environment(rank, nproc, port);
    std::vector<char*> argv, envp;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    for (const auto& e : environment) envp.push_back(const_cast<char*>(e.c_str()));
    envp.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, program.c_str(), nullptr, nullptr, argv.data(), envp.data());
    if (rc != 0) {
      stop_all(SIGKILL);
      for (const pid_t p : pids) ::waitpid(p, nullptr, 0);
      sigaction(SIGINT, &old_int, nullptr);
      sigaction(SIGTERM, &old_term, nullptr);
      throw core::Error(fmt::format("cannot start rank {} ({}): {}", rank, program, std::strerror(rc)));
    }
    pids.push_back(pid);
    rank_of[pid] = rank;
  }

  std::string first_failure;
  bool stopping = false;
  Clock::time_point kill_at{};
  bool passed_on = false;
  while (!rank_of.empty()) {
    if (forwarded_signal != 0 && !passed_on) {
      stop_all(forwarded_signal);
      passed_on = true;
      if (first_failure.empty()) first_failure = fmt::format("the launcher got signal {}", int(forwarded_signal));
      stopping = true;
      kill_at = Clock::now() + grace;
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, stopping ? WNOHANG : 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (pid == 0) {  // stopping: poll until the grace period is over
      if (Clock::now() >= kill_at) {
        stop_all(SIGKILL);
        kill_at = Clock::time_point::max();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    const auto it = rank_of.find(pid);
    if (it == rank_of.end()) continue;
    const int rank = it->second;
    rank_of.erase(it);
    if (failed(status) && first_failure.empty()) {
      first_failure = fmt::format("rank {} {}", rank, how_it_ended(status));
      stop_all(SIGTERM);
      stopping = true;
      kill_at = Clock::now() + grace;
    }
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  if (!first_failure.empty()) throw core::Error(first_failure + "; every rank was stopped");
  return 0;
}

}  // namespace sceneflow::train
