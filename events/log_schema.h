// The run log's schema: the single source of truth for table layout and its version.
// Writer and reader both take the DDL and the version from here; docs/SCHEMA.md explains it.
#pragma once
#include <string_view>

namespace dem::events {

// Bump on any incompatible change; readers refuse other versions.
inline constexpr int kSchemaVersion = 1;

// Executed once when a log is created.
extern const std::string_view kSchemaDDL;

}  // namespace dem::events
