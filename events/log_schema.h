// The run log's schema: the single source of truth for table layout and its version.
// Writer and reader both take the DDL and the version from here; docs/SCHEMA.md explains it.
#pragma once
#include <string_view>

namespace dem::events {

// Bump on any incompatible change; readers refuse other versions. Adding a table is not one:
// `checkpoints` came within version 1, and readers take a missing table as empty.
inline constexpr int kSchemaVersion = 1;

// Executed once when a log is created.
extern const std::string_view kSchemaDDL;
// The tables added within this version, idempotent: run when an existing log is reopened.
extern const std::string_view kSchemaAdditionsDDL;

}  // namespace dem::events
