#pragma once
// Files from elsewhere, read with a budget, and files written whole.
//
// Reading: a program never opens what it did not mean to. Only a regular
// file is read (a FIFO or a device such as /dev/zero would block or never
// end, a directory has no text), and only one no larger than the caller's
// limit; anything else is refused unread, with an InputError whose source is
// the path and whose problem says which rule refused it.
//
// Writing: the text goes to a temporary name beside the target, is flushed
// and checked, and is then renamed over the target, so a reader sees the old
// file or the new one, never half of one; a failed write throws and leaves
// no temporary behind.
//
// Pure functions of the file system; thread-safe where the files are not
// shared between threads.

#include "spir/util/input_error.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace spir {

/// Throws InputError unless `path` names a regular file (symbolic links
/// followed) of at most `max_bytes` bytes: "no such file", "not a regular
/// file", "larger than the N-byte limit". Returns its size in bytes.
std::uintmax_t checkBoundedFile(const std::filesystem::path& path, std::uintmax_t max_bytes);

/// The whole content of a file that checkBoundedFile accepts, as bytes.
/// Throws InputError as checkBoundedFile does, and "cannot read" when the
/// file cannot be opened or read, or grew past `max_bytes` while it was read.
std::string readBoundedFile(const std::filesystem::path& path, std::uintmax_t max_bytes);

/// Writes `bytes` to `path` through a temporary file in the same folder and
/// a rename. Throws std::runtime_error naming the path when any step fails
/// (the folder missing, the disk full, no permission); the temporary is
/// removed then. An existing target that is not a regular file (a device,
/// a FIFO, a folder) is refused, never replaced.
void writeFileAtomically(const std::filesystem::path& path, const std::string& bytes);

/// The temporary name writeFileAtomically writes `path` under before its
/// rename: a hidden file in the same folder, ".NAME.tmp.PID.N", unique within
/// the process. For writers that stream a file and rename it when done.
std::filesystem::path temporaryBeside(const std::filesystem::path& path);

/// The one rule for a program's output before it writes a byte: nothing at
/// `path`, or an empty folder, is free. Anything else is refused unless
/// `force`, and even then unless `is_earlier_output(path)` says it is this
/// program's own earlier output (never someone's other files). Returns true
/// when there is an earlier output that the new one is to replace (with
/// replaceOutput). Throws std::invalid_argument naming `option`, the path
/// and the rule: "--out runs/a: exists (--force replaces an earlier log)".
bool claimOutput(const std::filesystem::path& path, bool force, const std::string& option,
                 const std::string& what,
                 const std::function<bool(const std::filesystem::path&)>& is_earlier_output);

/// Puts a finished output, written under `temporary` (temporaryBeside), at
/// `path`: an earlier output there is renamed aside, the new one renamed in,
/// and the earlier one then removed, so `path` is never half of either.
/// Throws std::runtime_error naming the path when a rename fails (the
/// earlier output is put back then).
void replaceOutput(const std::filesystem::path& temporary, const std::filesystem::path& path);

/// True when `path` lies inside `folder`, "." and ".." applied (`path` need
/// not exist). With `follow_links`, both are resolved first, so a symbolic
/// link inside the folder that points out of it is outside (for a folder
/// from elsewhere, such as a log); without, the check is on the paths as
/// written (for the user's own folders, whose links are theirs). The folder
/// is not inside itself. A relative path is taken from the working directory.
bool isInsideFolder(const std::filesystem::path& path, const std::filesystem::path& folder,
                    bool follow_links = true);

/// The file name's extension with its dot, in ASCII lower case (".stl" for
/// "Robot.STL"); empty when there is none.
std::string lowerExtension(const std::filesystem::path& path);

}  // namespace spir
