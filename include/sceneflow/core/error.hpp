#pragma once
/// Typed exceptions of the library. The library never prints or exits; the
/// CLI turns these into one-line messages and exit codes.

#include <stdexcept>
#include <string>

namespace sceneflow::core {

/// Base class of every error the library throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file that cannot be read or written, or whose content is invalid.
/// what() reads "<path>: <reason>".
class FileError : public Error {
 public:
  FileError(std::string path, std::string reason);
  const std::string& path() const noexcept { return path_; }
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string path_;
  std::string reason_;
};

/// An invalid configuration value. what() reads "<key>: <reason>".
class ConfigError : public Error {
 public:
  ConfigError(std::string key, std::string reason);
  const std::string& key() const noexcept { return key_; }
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string key_;
  std::string reason_;
};

}  // namespace sceneflow::core
