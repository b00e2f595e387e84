// The project's version and the git revision it was configured from (cmake/version.cmake).
#pragma once

namespace dul {
extern const char* const kDulVersion;
extern const char* const kGitRevision;
}  // namespace dul
