// The program's version and the commit it was built from (the definitions are generated at build time by
// cmake/GitCommit.cmake, so a new commit recompiles one small file only).
#pragma once

namespace jamflow::cli {

const char* version();    // the project version, e.g. "0.1.0"
const char* gitCommit();  // short hash, "-dirty" appended when tracked files differed; "unknown" outside git

}  // namespace jamflow::cli
