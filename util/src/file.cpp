#include "spir/util/file.h"

#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace spir {

namespace fs = std::filesystem;

std::uintmax_t checkBoundedFile(const fs::path& path, std::uintmax_t max_bytes) {
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  if (!fs::exists(status)) throw InputError(path.string(), 0, "", "no such file");
  if (!fs::is_regular_file(status)) throw InputError(path.string(), 0, "", "not a regular file");
  const std::uintmax_t bytes = fs::file_size(path, error);
  if (error) throw InputError(path.string(), 0, "", "cannot read its size");
  if (bytes > max_bytes) {
    throw InputError(path.string(), 0, "",
                     "larger than the " + std::to_string(max_bytes) + "-byte limit");
  }
  return bytes;
}

std::string readBoundedFile(const fs::path& path, std::uintmax_t max_bytes) {
  const std::uintmax_t bytes = checkBoundedFile(path, max_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), 0, "", "cannot read");
  std::string text(static_cast<std::size_t>(bytes), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (static_cast<std::uintmax_t>(in.gcount()) != bytes) {
    throw InputError(path.string(), 0, "", "cannot read");
  }
  // A file that grew since its size was taken is refused, not cut short.
  if (in.peek() != std::ifstream::traits_type::eof()) {
    throw InputError(path.string(), 0, "",
                     "larger than the " + std::to_string(max_bytes) + "-byte limit");
  }
  return text;
}

fs::path temporaryBeside(const fs::path& path) {
  static std::atomic<unsigned> serial{0};
  std::string name = ".";
  name.append(path.filename().string()).append(".tmp.").append(std::to_string(::getpid()));
  name.append(".").append(std::to_string(serial++));
  return path.parent_path() / name;
}

void writeFileAtomically(const fs::path& path, const std::string& bytes) {
  std::error_code status_error;
  const fs::file_status status = fs::status(path, status_error);
  if (fs::exists(status) && !fs::is_regular_file(status)) {
    // A device or FIFO is not replaced by a file (/dev/full stays a device).
    throw std::runtime_error(path.string() + ": cannot write (not a regular file)");
  }
  const fs::path temporary = temporaryBeside(path);
  const auto fail = [&](const std::string& what) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw std::runtime_error(path.string() + ": " + what);
  };
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) fail("cannot write (cannot create a file in its folder)");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) fail("cannot write (" + std::to_string(bytes.size()) + " bytes)");
    out.close();
    if (!out) fail("cannot write (closing the file failed)");
  }
  std::error_code error;
  fs::rename(temporary, path, error);
  if (error) fail("cannot write (rename: " + error.message() + ")");
}

bool claimOutput(const fs::path& path, bool force, const std::string& option,
                 const std::string& what,
                 const std::function<bool(const fs::path&)>& is_earlier_output) {
  std::error_code error;
  const fs::file_status status = fs::symlink_status(path, error);
  if (!fs::exists(status)) return false;
  if (fs::is_directory(status) && fs::is_empty(path, error) && !error) return false;
  const std::string where = option + " " + path.string();
  if (!is_earlier_output(path)) {
    throw std::invalid_argument(where + ": exists and is not " + what +
                                ": refusing to replace it, even with --force");
  }
  if (!force) {
    throw std::invalid_argument(where + ": exists (--force replaces an earlier " +
                                what.substr(what.find(' ') + 1) + ")");
  }
  return true;
}

void replaceOutput(const fs::path& temporary, const fs::path& path) {
  std::error_code error;
  fs::path aside;
  if (fs::exists(fs::symlink_status(path, error))) {
    aside = temporaryBeside(path);
    fs::rename(path, aside, error);
    if (error) {
      throw std::runtime_error(path.string() + ": cannot replace it (rename: " + error.message() +
                               ")");
    }
  }
  fs::rename(temporary, path, error);
  if (error) {
    std::error_code ignored;
    if (!aside.empty()) fs::rename(aside, path, ignored);
    throw std::runtime_error(path.string() + ": cannot write (rename: " + error.message() + ")");
  }
  if (!aside.empty()) fs::remove_all(aside, error);
}

bool isInsideFolder(const fs::path& path, const fs::path& folder, bool follow_links) {
  std::error_code error;
  fs::path root = fs::absolute(folder, error).lexically_normal();
  fs::path full = fs::absolute(path, error).lexically_normal();
  if (follow_links && !error) {
    root = fs::weakly_canonical(root, error);
    if (!error) full = fs::weakly_canonical(full, error);
  }
  if (error) return false;
  const fs::path rest = full.lexically_relative(root);
  return !rest.empty() && rest != "." && *rest.begin() != "..";
}

std::string lowerExtension(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

}  // namespace spir
