// The run log's SQL, made from the manifest (log_manifest.h): the DDL a new log is created
// with, the tables added within the version, and each table's INSERT and SELECT.
#pragma once
#include <string>

#include "log_manifest.h"

namespace dem::events {

// Executed once when a log is created. Its text is version 1's byte for byte (SQLite keeps it
// in sqlite_master; tests/log/schema-v1.sql).
const std::string& schema_ddl();
// The tables added within this version, idempotent: run when an existing log is reopened.
const std::string& schema_additions_ddl();

// `verb` INTO t(every column) VALUES(?1, ?2, ...): column k binds as parameter k + 1; one
// left unbound is NULL (events.id: SQLite numbers it).
std::string insert_sql(const Table& t, std::string_view verb = "INSERT OR REPLACE");
// SELECT every column FROM t, then `rest` (" WHERE ... ORDER BY ..."): column k reads as k.
std::string select_sql(const Table& t, std::string_view rest);

}  // namespace dem::events
