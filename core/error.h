// The project's exception types. Each message is complete on its own: it names the file, the
// key or the tensor at fault, so callers print `what()` and nothing else.
#pragma once

#include <stdexcept>
#include <string>

namespace dul {

// Base of every error the project throws on purpose.
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A bad config: unknown key, wrong type, invalid value, bad override, `_base_` problem.
struct ConfigError : Error {
  using Error::Error;
};

// A file whose content is malformed (safetensors, images, model files, dataset trees).
struct FormatError : Error {
  using Error::Error;
};

// A plugin registry problem: duplicate or unknown name.
struct RegistryError : Error {
  using Error::Error;
};

// An option struct's validate() rejects a value. `field` is the key as written in YAML, so the
// config reader can point at that key's line.
struct OptionError : Error {
  OptionError(std::string field_name, const std::string& message)
      : Error(field_name + ": " + message), field(std::move(field_name)), reason(message) {}
  std::string field;
  std::string reason;
};

}  // namespace dul
