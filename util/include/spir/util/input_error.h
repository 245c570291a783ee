#pragma once
// The one error for bad data from outside: a file, message or option that
// cannot be taken. It names where the problem is (the file or other source,
// the line when there is one, the dotted key when there is one) and what it
// is, as "source:line: key: problem". The configuration, log and mesh errors
// derive from it, so a program can catch every refusal of its input in one
// place and still tell them apart.

#include <stdexcept>
#include <string>

namespace spir {

class InputError : public std::runtime_error {
 public:
  /// `line` 0 and an empty `key` leave those parts out of the message.
  InputError(std::string source, int line, std::string key, const std::string& problem);

  const std::string& source() const { return source_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  /// The problem alone, without where it is.
  const std::string& problem() const { return problem_; }

 private:
  std::string source_;
  int line_;
  std::string key_;
  std::string problem_;
};

}  // namespace spir
