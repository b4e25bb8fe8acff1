#pragma once
// Outputs are written atomically, and a command writes every one of its outputs or none.
//
// Each output is first written in full to a temporary file beside its destination
// ("<path>.tmp.<pid>.<counter>.<random>", created exclusively) and fsynced; only when every output
// of the command is staged are they renamed into place, in one step (OutputSet::Commit), with
// SIGINT/SIGTERM/SIGHUP held off for those few renames, and the folders fsynced. So:
//  - a reader never sees half a file, and a failed run leaves the old files in place;
//  - a command that fails after staging some outputs leaves nothing new behind (the destructor
//    removes the temporary files);
//  - on SIGINT, SIGTERM or SIGHUP every temporary file not yet committed is removed by a signal
//    handler before the process ends with that signal (SIGKILL or a power cut can leave a
//    "<path>.tmp.*" file, never a partial output).
// An output path that is a symbolic link is replaced by a regular file (the link's target is left
// alone): rename replaces the link itself. See docs/limits.md.
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace avs::io {

// Receives an output's contents piece by piece (OutputSet::StageStreamed).
using TextSink = std::function<void(std::string_view)>;

// The outputs of one command. Every Stage/Check refuses (IoError) a path that names one of
// `inputs`, an existing directory, or a path whose folder cannot be created.
class OutputSet {
 public:
  explicit OutputSet(std::vector<std::string> inputs = {});
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet();  // removes every staged file not committed

  // Before any work: throws IoError when `path` could not be written (see above). Empty paths
  // are ignored (an optional output not asked for).
  void Check(const std::string& path) const;
  // Writes `contents` to a temporary file beside `path` (creating its folder) and fsyncs it.
  void Stage(const std::string& path, const std::string& contents);
  // The same for an output too large to hold in memory (`avs design --csv` of a large study):
  // `write` hands the contents to its sink piece by piece, and they go to the temporary file as
  // they come (1 MiB at a time). If `write` throws, the temporary file is removed.
  void StageStreamed(const std::string& path, const std::function<void(const TextSink&)>& write);
  // Renames every staged file into place, in staging order (stage a manifest last), then fsyncs
  // each folder. Returns the committed paths. Throws IoError if a rename fails (the files not yet
  // renamed are removed).
  std::vector<std::string> Commit();

  const std::vector<std::string>& inputs() const { return inputs_; }

 private:
  struct Staged {
    std::string path, tmp;
    int slot;  // in the signal handler's registry
  };
  void Discard();
  std::vector<std::string> inputs_;
  std::vector<Staged> staged_;
};

// A folder written all or nothing (`avs simulate --out` over an existing dataset; docs/limits.md).
// Every file goes into a new hidden folder beside it (".<name>.new.<pid>.<random>"); Commit then
// carries over every file of the old folder that is neither written anew nor listed in `drop`
// (as hard links, so an input that lives in the folder is never deleted, e.g. a simulation file
// inside the dataset it simulates), and swaps the two folders in one atomic step (Linux
// renameat2 RENAME_EXCHANGE); the old folder is removed last. A reader therefore sees the old
// folder or the new one, never a mix. On SIGINT/SIGTERM/SIGHUP before the swap the new folder is
// removed; SIGKILL can leave the hidden folder (never the dataset itself half-written), which can
// be deleted. Inputs: a staged file may replace an input in the folder only with the same bytes
// (a head copied over itself); any other overwrite of an input is refused (IoError).
class FolderCommit {
 public:
  FolderCommit(std::string folder, std::vector<std::string> inputs);
  FolderCommit(const FolderCommit&) = delete;
  FolderCommit& operator=(const FolderCommit&) = delete;
  ~FolderCommit();  // removes the new folder unless committed

  const std::string& folder() const { return folder_; }
  // `relative`: a path inside the folder ("images/f000-left.png"), written and fsynced now.
  void Stage(const std::string& relative, const std::string& contents);
  // Returns the committed paths (folder/relative, staging order). `drop`: relative paths of old
  // files not to carry over (the old dataset's images and manifest); an input is always kept.
  std::vector<std::string> Commit(const std::vector<std::string>& drop);

 private:
  void MakeFolder(const std::string& path);
  void Discard();
  std::string folder_, staging_;
  std::vector<std::string> inputs_;
  std::vector<std::string> staged_;           // relative paths
  std::vector<std::pair<std::string, int>> temporaries_;  // path in staging, signal slot (files, then folders)
  bool committed_ = false;
};

// One output: an OutputSet of one file, committed at once. Throws IoError (model/io/input_error.h)
// when the file cannot be written or would overwrite one of `inputs`.
void WriteFileAtomically(const std::string& path, const std::string& contents,
                         const std::vector<std::string>& inputs = {});

// Before long work: throws IoError when an output path names one of the inputs.
void CheckOutputsAreNotInputs(const std::vector<std::string>& outputs,
                              const std::vector<std::string>& inputs);

// True when a and b name the same existing file (or the same path when neither exists).
bool SameFile(const std::string& a, const std::string& b);

// A new temporary path beside `path` (pid, a process-wide counter and random bits), registered
// for removal on SIGINT/SIGTERM/SIGHUP until ReleaseTemporary(slot). For writers that produce a
// whole folder (the dataset writer) as well as OutputSet.
std::string NewTemporaryPath(const std::string& path, int* slot);
void ReleaseTemporary(int slot);

}  // namespace avs::io
