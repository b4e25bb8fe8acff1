#include "model/io/atomic_file.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <random>
#include <set>
#include <stdio.h>  // renameat2

#include "model/io/input_error.h"

namespace avs::io {

namespace fs = std::filesystem;

namespace {

// ---- Temporary files removed on SIGINT/SIGTERM/SIGHUP --------------------------------------
// The handler may only call async-signal-safe functions, so the registry is a fixed table of
// chunks that is only ever appended to: a slot holds a path (never freed while the process
// lives) and an atomic state; the handler unlinks every slot whose state is kLive.
constexpr int kChunk = 4096, kMaxChunks = 4096;
enum SlotState : int { kFree = 0, kLive = 1, kDone = 2 };
struct Slot {
  std::atomic<int> state{kFree};
  std::atomic<const char*> path{nullptr};
  std::atomic<bool> folder{false};  // a staging folder (FolderCommit): removed after the files in it
};
std::atomic<Slot*> g_chunks[kMaxChunks];
std::atomic<int> g_next_slot{0};
std::once_flag g_install_once;
constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};

void RemoveLiveTemporaries() {
  int last = -1;
  for (int c = 0; c < kMaxChunks; ++c) {
    Slot* chunk = g_chunks[c].load();
    if (!chunk) break;
    for (int i = 0; i < kChunk; ++i)
      if (chunk[i].state.load() == kLive) {
        last = c * kChunk + i;
        const char* p = chunk[i].path.load();
        if (p && !chunk[i].folder.load()) ::unlink(p);
      }
  }
  // Folders last, innermost (registered later) first; rmdir removes only an empty one.
  for (int slot = last; slot >= 0; --slot) {
    Slot& s = g_chunks[slot / kChunk].load()[slot % kChunk];
    const char* p = s.path.load();
    if (s.state.load() == kLive && s.folder.load() && p) ::rmdir(p);
  }
}

extern "C" void OnTerminatingSignal(int sig) {
  RemoveLiveTemporaries();
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void InstallHandlers() {
  for (int sig : kSignals) {
    struct sigaction old;
    if (::sigaction(sig, nullptr, &old) != 0) continue;
    if (old.sa_handler != SIG_DFL || (old.sa_flags & SA_SIGINFO)) continue;  // respect nohup, other handlers
    struct sigaction sa {};
    sa.sa_handler = OnTerminatingSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    ::sigaction(sig, &sa, nullptr);
  }
}

Slot& SlotAt(int slot) { return g_chunks[slot / kChunk].load()[slot % kChunk]; }

std::mutex g_chunk_mutex;

int RegisterTemporary(const std::string& path, bool folder = false) {
  std::call_once(g_install_once, InstallHandlers);
  const int slot = g_next_slot.fetch_add(1);
  if (slot >= kChunk * kMaxChunks) throw IoError(path + ": too many temporary files in one run");
  {
    std::lock_guard<std::mutex> lock(g_chunk_mutex);
    if (!g_chunks[slot / kChunk].load()) g_chunks[slot / kChunk].store(new Slot[kChunk]);
  }
  Slot& s = SlotAt(slot);
  s.path.store(::strdup(path.c_str()));
  s.folder.store(folder);
  s.state.store(kLive);
  return slot;
}

// Blocks the terminating signals in this thread for a scope (the commit's renames).
class HoldSignals {
 public:
  HoldSignals() {
    sigset_t set;
    sigemptyset(&set);
    for (int sig : kSignals) sigaddset(&set, sig);
    pthread_sigmask(SIG_BLOCK, &set, &old_);
  }
  ~HoldSignals() { pthread_sigmask(SIG_SETMASK, &old_, nullptr); }

 private:
  sigset_t old_;
};

std::string Why() { return std::strerror(errno); }

void FsyncFolder(const std::string& folder) {
  const int fd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);  // best effort: some filesystems refuse fsync on a folder
  ::close(fd);
}

std::string FolderOf(const std::string& path) {
  const fs::path p(path);
  return p.has_parent_path() ? p.parent_path().string() : ".";
}

void WriteAll(int fd, std::string_view contents, const std::string& path) {
  size_t done = 0;
  while (done < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw IoError(path + ": write failed (" + Why() + ")");
    }
    done += static_cast<size_t>(n);
  }
}

void WriteAllAndSync(int fd, std::string_view contents, const std::string& path) {
  WriteAll(fd, contents, path);
  if (::fsync(fd) != 0) throw IoError(path + ": write failed (" + Why() + ")");
}

}  // namespace

std::string NewTemporaryPath(const std::string& path, int* slot) {
  static std::atomic<unsigned long> counter{0};
  static const unsigned long long salt = [] {
    std::random_device rd;
    return (static_cast<unsigned long long>(rd()) << 32) ^ rd();
  }();
  const unsigned long n = counter.fetch_add(1);
  char buf[96];
  std::snprintf(buf, sizeof buf, ".tmp.%ld.%lu.%08llx", static_cast<long>(::getpid()), n,
                (salt ^ (n * 0x9E3779B97F4A7C15ULL)) & 0xffffffffULL);
  const std::string tmp = path + buf;
  *slot = RegisterTemporary(tmp);
  return tmp;
}

void ReleaseTemporary(int slot) {
  if (slot >= 0) SlotAt(slot).state.store(kDone);
}

bool SameFile(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}

void CheckOutputsAreNotInputs(const std::vector<std::string>& outputs,
                              const std::vector<std::string>& inputs) {
  for (const std::string& out : outputs)
    for (const std::string& in : inputs)
      if (!out.empty() && !in.empty() && SameFile(in, out))
        throw IoError(out + ": refusing to overwrite an input file");
}

OutputSet::OutputSet(std::vector<std::string> inputs) : inputs_(std::move(inputs)) {}

OutputSet::~OutputSet() { Discard(); }

void OutputSet::Discard() {
  for (const Staged& s : staged_) {
    ::unlink(s.tmp.c_str());
    ReleaseTemporary(s.slot);
  }
  staged_.clear();
}

void OutputSet::Check(const std::string& path) const {
  if (path.empty()) return;
  CheckOutputsAreNotInputs({path}, inputs_);
  for (const Staged& s : staged_)
    if (SameFile(s.path, path)) throw IoError(path + ": the same output is written twice");
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(path, ec);
  if (fs::is_directory(st)) throw IoError(path + ": is a folder (expected a file name)");
  // The nearest existing folder must be a folder and writable.
  fs::path folder = fs::path(path).parent_path();
  if (folder.empty()) folder = ".";
  while (!fs::exists(folder, ec) && folder.has_parent_path() && folder != folder.parent_path())
    folder = folder.parent_path();
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec))
    throw IoError(path + ": cannot write under '" + folder.string() + "', which is a file, not a folder");
  if (fs::exists(folder, ec) && ::access(folder.c_str(), W_OK | X_OK) != 0)
    throw IoError(path + ": cannot write in folder '" + folder.string() + "' (" + Why() + ")");
}

void OutputSet::Stage(const std::string& path, const std::string& contents) {
  StageStreamed(path, [&](const TextSink& append) { append(contents); });
}

void OutputSet::StageStreamed(const std::string& path, const std::function<void(const TextSink&)>& write) {
  Check(path);
  const std::string folder = FolderOf(path);
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw IoError(path + ": cannot create folder '" + folder + "' (" + ec.message() + ")");
  int slot = -1;
  const std::string tmp = NewTemporaryPath(path, &slot);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    const std::string why = Why();
    ReleaseTemporary(slot);
    throw IoError(path + ": cannot write (" + why + ")");
  }
  try {
    constexpr size_t kChunk = size_t{1} << 20;
    std::string buffer;
    write([&](std::string_view piece) {
      if (buffer.size() + piece.size() > kChunk) {
        WriteAll(fd, buffer, path);
        buffer.clear();
      }
      if (piece.size() > kChunk) WriteAll(fd, piece, path);  // a large piece goes as it is
      else buffer.append(piece);
    });
    WriteAllAndSync(fd, buffer, path);
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    ReleaseTemporary(slot);
    throw;
  }
  if (::close(fd) != 0) {
    const std::string why = Why();
    ::unlink(tmp.c_str());
    ReleaseTemporary(slot);
    throw IoError(path + ": write failed (" + why + ")");
  }
  staged_.push_back({path, tmp, slot});
}

std::vector<std::string> OutputSet::Commit() {
  std::vector<std::string> done;
  std::string failure;
  {
    HoldSignals hold;
    for (Staged& s : staged_) {
      if (!failure.empty()) break;
      if (std::rename(s.tmp.c_str(), s.path.c_str()) != 0) {
        failure = s.path + ": cannot rename temporary file into place (" + Why() + ")";
        break;
      }
      ReleaseTemporary(s.slot);
      s.slot = -1;
      s.tmp.clear();
      done.push_back(s.path);
    }
    std::set<std::string> folders;
    for (const std::string& p : done) folders.insert(FolderOf(p));
    for (const std::string& f : folders) FsyncFolder(f);
  }
  std::vector<Staged> rest;
  for (Staged& s : staged_)
    if (!s.tmp.empty()) rest.push_back(s);
  staged_ = std::move(rest);
  Discard();
  if (!failure.empty()) {
    std::string written;
    for (const std::string& p : done) written += (written.empty() ? "" : ", ") + p;
    throw IoError(failure + (done.empty() ? "; nothing was written" : "; already written: " + written));
  }
  return done;
}

void WriteFileAtomically(const std::string& path, const std::string& contents,
                         const std::vector<std::string>& inputs) {
  OutputSet out(inputs);
  out.Stage(path, contents);
  out.Commit();
}


// ---- FolderCommit ------------------------------------------------------------------------

FolderCommit::FolderCommit(std::string folder, std::vector<std::string> inputs)
    : folder_(std::move(folder)), inputs_(std::move(inputs)) {
  while (folder_.size() > 1 && folder_.back() == '/') folder_.pop_back();
  std::error_code ec;
  const fs::path p(folder_);
  if (fs::exists(p, ec) && !fs::is_directory(p, ec)) throw IoError(folder_ + ": is a file, not a folder");
  fs::path parent = fs::absolute(p, ec).parent_path();
  if (!fs::exists(parent, ec)) {
    fs::create_directories(parent, ec);
    if (ec) throw IoError(folder_ + ": cannot create folder '" + parent.string() + "' (" + ec.message() + ")");
  }
  if (::access(parent.c_str(), W_OK | X_OK) != 0)
    throw IoError(folder_ + ": cannot write in folder '" + parent.string() + "' (" + Why() + ")");
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  char buf[64];
  std::snprintf(buf, sizeof buf, ".new.%ld.%u.%08x", static_cast<long>(::getpid()), counter.fetch_add(1), rd());
  staging_ = (parent / ("." + fs::absolute(p, ec).filename().string() + buf)).string();
  MakeFolder(staging_);
}

FolderCommit::~FolderCommit() { Discard(); }

void FolderCommit::MakeFolder(const std::string& path) {
  const int slot = RegisterTemporary(path, /*folder=*/true);
  if (::mkdir(path.c_str(), 0777) != 0 && errno != EEXIST) {
    const std::string why = Why();
    ReleaseTemporary(slot);
    throw IoError(path + ": cannot create folder (" + why + ")");
  }
  temporaries_.push_back({path, slot});
}

void FolderCommit::Discard() {
  if (committed_) return;
  // Files first, then folders innermost first (the order they were made in, reversed).
  for (auto it = temporaries_.rbegin(); it != temporaries_.rend(); ++it) {
    std::error_code ec;
    if (fs::is_directory(fs::symlink_status(it->first, ec))) ::rmdir(it->first.c_str());
    else ::unlink(it->first.c_str());
    ReleaseTemporary(it->second);
  }
  temporaries_.clear();
}

void FolderCommit::Stage(const std::string& relative, const std::string& contents) {
  const fs::path rel = fs::path(relative).lexically_normal();
  if (rel.empty() || rel.is_absolute() || *rel.begin() == "..")
    throw IoError(folder_ + "/" + relative + ": not a path inside the folder");
  for (const std::string& s : staged_)
    if (s == rel.string()) throw IoError(folder_ + "/" + relative + ": the same output is written twice");
  // An input in the folder may only be replaced by its own bytes.
  const std::string old_path = (fs::path(folder_) / rel).string();
  for (const std::string& in : inputs_)
    if (!in.empty() && SameFile(in, old_path)) {
      std::ifstream f(in, std::ios::binary);
      std::stringstream ss;
      ss << f.rdbuf();
      if (!f || ss.str() != contents) throw IoError(old_path + ": refusing to overwrite an input file");
    }
  fs::path dir = fs::path(staging_);
  for (auto it = rel.begin(); std::next(it) != rel.end(); ++it) {
    dir /= *it;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) MakeFolder(dir.string());
  }
  const std::string path = (fs::path(staging_) / rel).string();
  const int slot = RegisterTemporary(path);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    const std::string why = Why();
    ReleaseTemporary(slot);
    throw IoError(old_path + ": cannot write (" + why + ")");
  }
  temporaries_.push_back({path, slot});
  try {
    WriteAllAndSync(fd, contents, old_path);
  } catch (...) {
    ::close(fd);
    throw;
  }
  if (::close(fd) != 0) throw IoError(old_path + ": write failed (" + Why() + ")");
  staged_.push_back(rel.string());
}

std::vector<std::string> FolderCommit::Commit(const std::vector<std::string>& drop) {
  std::set<std::string> skip(staged_.begin(), staged_.end());
  for (const std::string& d : drop) {
    const std::string rel = fs::path(d).lexically_normal().string();
    bool input = false;
    for (const std::string& in : inputs_) input = input || (!in.empty() && SameFile(in, (fs::path(folder_) / rel).string()));
    if (!input) skip.insert(rel);
  }
  HoldSignals hold;
  std::error_code ec;
  const bool exists = fs::is_directory(folder_, ec);
  if (exists) {
    // Carry over the old folder's other files, as hard links (a copy where links are refused).
    for (auto it = fs::recursive_directory_iterator(folder_, ec); !ec && it != fs::recursive_directory_iterator();
         it.increment(ec)) {
      const fs::path rel = it->path().lexically_relative(folder_);
      const fs::path to = fs::path(staging_) / rel;
      std::error_code e2;
      if (it->is_directory(e2) && !it->is_symlink(e2)) {
        if (!fs::is_directory(to, e2)) MakeFolder(to.string());
        continue;
      }
      if (skip.count(rel.string())) continue;
      const int slot = RegisterTemporary(to.string());
      if (::link(it->path().c_str(), to.c_str()) != 0) {
        fs::copy(it->path(), to, fs::copy_options::copy_symlinks, e2);
        if (e2) {
          ReleaseTemporary(slot);
          throw IoError(it->path().string() + ": cannot carry over into the new folder (" + e2.message() + "); nothing was changed");
        }
      }
      temporaries_.push_back({to.string(), slot});
    }
    if (ec) throw IoError(folder_ + ": cannot read the old folder (" + ec.message() + "); nothing was changed");
  }
  for (const auto& [path, slot] : temporaries_)
    if (fs::is_directory(fs::symlink_status(path, ec))) FsyncFolder(path);
  // The swap: one atomic exchange where the filesystem has it; else two renames (a crash between
  // them leaves the old folder under the hidden name and no folder at the path).
  std::string old_copy;
  if (!exists) {
    if (std::rename(staging_.c_str(), folder_.c_str()) != 0)
      throw IoError(folder_ + ": cannot rename the new folder into place (" + Why() + "); nothing was written");
  } else if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, folder_.c_str(), RENAME_EXCHANGE) == 0) {
    old_copy = staging_;
  } else if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) {
    old_copy = staging_ + ".old";
    if (std::rename(folder_.c_str(), old_copy.c_str()) != 0)
      throw IoError(folder_ + ": cannot move the old folder aside (" + Why() + "); nothing was changed");
    if (std::rename(staging_.c_str(), folder_.c_str()) != 0) {
      const std::string why = Why();
      std::rename(old_copy.c_str(), folder_.c_str());
      throw IoError(folder_ + ": cannot rename the new folder into place (" + why + "); the old folder is kept");
    }
  } else {
    throw IoError(folder_ + ": cannot swap in the new folder (" + Why() + "); nothing was changed");
  }
  committed_ = true;
  for (const auto& [path, slot] : temporaries_) ReleaseTemporary(slot);
  temporaries_.clear();
  FsyncFolder(FolderOf(folder_));
  if (!old_copy.empty()) fs::remove_all(old_copy, ec);  // the old folder; its carried files live on as links
  std::vector<std::string> done;
  for (const std::string& rel : staged_) done.push_back((fs::path(folder_) / rel).string());
  return done;
}

}  // namespace avs::io
