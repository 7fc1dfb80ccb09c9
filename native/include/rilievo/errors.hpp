#pragma once
// What a run throws, so that every front end (the CLI, Python, Blender) can say it in words a
// user can act on: no exception's raw text ("std::bad_alloc") reaches anyone.
#include <stdexcept>
#include <string>

namespace rilievo {

// Input the caller can fix (bad mesh, bad parameter, bad handle file). The CLI prints its message
// as the one-line reason and exits 2; the Python module raises ValueError.
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Memory ran out: "out of memory while <activity> (about N GB needed, M GB free)". The CLI exits
// 1; the Python module raises MemoryError.
class OutOfMemoryError : public std::runtime_error {
 public:
  // `needed_bytes` 0: not known.
  OutOfMemoryError(const std::string& activity, double needed_bytes, double free_bytes);
};

// Any other failure, named by what was being done: "<activity> failed: <why>". RuntimeError.
class StageError : public std::runtime_error {
 public:
  StageError(const std::string& activity, const std::string& why);
};

// The caller asked the run to stop; it stopped at a stage boundary and changed nothing the caller
// holds. The Python module raises rilievo.Cancelled.
class Cancelled : public std::runtime_error {
 public:
  explicit Cancelled(const std::string& when);  // "before solving the attachment"
};

// Inside a catch (...) block: rethrows what was caught as one of the errors above, naming
// `activity` ("reading 'model.ply'", "solving the attachment") and, when memory ran out, the
// `needed_bytes` estimated for it (0: not known).
[[noreturn]] void rethrow_named(const std::string& activity, double needed_bytes = 0.0);

}  // namespace rilievo
